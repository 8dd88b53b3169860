//! RGB pixels and their PNG encoding.

pub type Rgb = [u8; 3];

/// `w` x `h` RGB pixels (top row first) as an 8-bit PNG. Fast compression: maps
/// are regenerated on demand.
pub fn encode_png(w: usize, h: usize, data: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w as u32, h as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Fast);
        // Writing into a Vec fails only on a zero-sized image or an internal bug.
        let written = enc
            .write_header()
            .and_then(|mut w| w.write_image_data(data));
        if written.is_err() {
            out.clear();
        }
    }
    out
}
