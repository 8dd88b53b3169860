//! The formats an upload may come in, by media type, and the query parameters
//! each takes; [`FileFormat`] is the subset that is a file [`super::import`] reads
//! (a JSON body is a terrain description, decoded by `terrain::source`).

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// A terrain file format, as chosen by the upload's media type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// A JSON grid or generator (`GridJson`, `GeneratorSpec`), decoded by
    /// `terrain::source`: a description, not a file.
    Json,
    /// ESRI ASCII grid (`.asc`).
    Asc,
    /// GeoTIFF, one band.
    GeoTiff,
    /// 16-bit greyscale PNG heightmap.
    Png16,
    /// Raw little-endian f32, row 0 (south) first.
    F32,
}

impl Format {
    /// The format of a media type (its essence, parameters ignored), if we read it.
    pub fn from_media_type(content_type: &str) -> Option<Format> {
        let essence = content_type
            .split(';')
            .next()
            .unwrap_or("")
            .trim()
            .to_ascii_lowercase();
        match essence.as_str() {
            "application/json" => Some(Format::Json),
            e if e.ends_with("+json") => Some(Format::Json),
            "text/plain" | "application/x-esri-ascii-grid" => Some(Format::Asc),
            "image/tiff" | "image/geotiff" => Some(Format::GeoTiff),
            "image/png" => Some(Format::Png16),
            "application/octet-stream" => Some(Format::F32),
            _ => None,
        }
    }

    /// The media types accepted, for error messages and the API description.
    pub const MEDIA_TYPES: [&'static str; 6] = [
        "application/json",
        "text/plain",
        "application/x-esri-ascii-grid",
        "image/tiff",
        "image/png",
        "application/octet-stream",
    ];

    /// Query parameters this format takes; anything else is refused, so a typo such
    /// as `cellsize` is an error and not a silently ignored default.
    pub fn params(self) -> &'static [&'static str] {
        match self {
            Format::Json => &[],
            Format::Asc => &["crs"],
            Format::GeoTiff => &["cell_size", "x0", "y0", "resample", "crs"],
            Format::Png16 => &[
                "cell_size",
                "z_scale",
                "z_offset",
                "x0",
                "y0",
                "nodata",
                "crs",
            ],
            Format::F32 => &["rows", "cols", "cell_size", "x0", "y0", "nodata", "crs"],
        }
    }
}

/// The file formats a JSON request may carry inline (as `POST /v1/terrains` takes
/// them by Content-Type).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum FileFormat {
    /// ESRI ASCII grid.
    Asc,
    /// Single-band GeoTIFF.
    Geotiff,
    /// 16-bit greyscale PNG heightmap (needs `cell_size`).
    Png16,
    /// Raw little-endian f32, row 0 = south first (needs `rows`, `cols`, `cell_size`).
    F32,
}

impl FileFormat {
    pub fn format(self) -> Format {
        match self {
            FileFormat::Asc => Format::Asc,
            FileFormat::Geotiff => Format::GeoTiff,
            FileFormat::Png16 => Format::Png16,
            FileFormat::F32 => Format::F32,
        }
    }
}

impl Format {
    /// The file format this is, or `None` for JSON (a description, not a file).
    pub fn file(self) -> Option<FileFormat> {
        match self {
            Format::Json => None,
            Format::Asc => Some(FileFormat::Asc),
            Format::GeoTiff => Some(FileFormat::Geotiff),
            Format::Png16 => Some(FileFormat::Png16),
            Format::F32 => Some(FileFormat::F32),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn media_types_pick_formats() {
        assert_eq!(
            Format::from_media_type("Application/JSON; charset=utf-8"),
            Some(Format::Json)
        );
        assert_eq!(Format::from_media_type("text/plain"), Some(Format::Asc));
        assert_eq!(Format::from_media_type("image/tiff"), Some(Format::GeoTiff));
        assert_eq!(Format::from_media_type("image/png"), Some(Format::Png16));
        assert_eq!(
            Format::from_media_type("application/octet-stream"),
            Some(Format::F32)
        );
        assert_eq!(Format::from_media_type("image/jpeg"), None);
        for t in Format::MEDIA_TYPES {
            assert!(Format::from_media_type(t).is_some(), "{t}");
        }
    }
}
