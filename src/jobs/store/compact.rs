//! A finished job's result as both stores keep it: compressed bytes behind a
//! format byte, read back into the very JSON text that was stored (the views
//! embed it verbatim). A thesis job's 14.8 KB of JSON is some 530 floats of 17
//! digits among keys that repeat: zstd alone keeps a third of it. So the numbers
//! are taken out of the text and kept as bits (a float that prints back the same
//! from its f64, as all serde_json writes do), and zstd, with a dictionary
//! trained on such parts of our own results, compresses the lot to a fifth
//! (figures in loadtest/RESULTS.md, "Compact results").
//!
//! The first byte says how to read the rest. JSON text never starts with a byte
//! below 0x09, so those are the formats; any other first byte is JSON text as
//! releases before compaction stored it (PostgreSQL's old `result` column, or a
//! SQLite TEXT value), read as it is. A new dictionary takes a new format byte;
//! the old one stays for the rows written with it until the TTL has taken them.

use std::cell::RefCell;
use std::sync::LazyLock;
use zstd::bulk::Decompressor;
use zstd::dict::DecoderDictionary;
use zstd::zstd_safe::CCtx;

/// zstd of the JSON text, without a dictionary: for text [`split`] cannot take
/// apart (none that serde_json writes).
const ZSTD_TEXT: u8 = 1;
/// zstd with [`DICTIONARY_1`] of the JSON [`split`] into skeleton and numbers.
const SPLIT_DICT_1: u8 = 2;

/// The dictionary of format 2, trained on split results of every task and
/// family on several terrains: `UPDATE_DICTIONARY=1 cargo test --test
/// compaction -- --ignored generator` makes it again (and, without the
/// variable, checks that it is what the generator makes). Never replace it in
/// place: rows written with it need it to be read.
pub const DICTIONARY_1: &[u8] = include_bytes!("dictionaries/results-1.zdict");

/// zstd's level for stored results (loadtest/RESULTS.md, "Compact results":
/// level 19 saves 3 % more).
pub const LEVEL: i32 = 3;

/// No stored result is larger (a damaged length cannot ask for more memory).
const MAX_RESULT_BYTES: u64 = 1 << 30;

static DECODE_1: LazyLock<DecoderDictionary<'static>> =
    LazyLock::new(|| DecoderDictionary::copy(DICTIONARY_1));

thread_local! {
    // One context per thread (the committer, planner threads, readers): a
    // context costs some hundred KB and microseconds to set up.
    static COMPRESSOR: RefCell<CCtx<'static>> = RefCell::new(CCtx::create());
    static DECOMPRESSOR: RefCell<Option<Decompressor<'static>>> = const { RefCell::new(None) };
}

fn with_format(format: u8, frame: Vec<u8>) -> Vec<u8> {
    let mut out = Vec::with_capacity(frame.len() + 1);
    out.push(format);
    out.extend_from_slice(&frame);
    out
}

/// `json` as it is stored. Should zstd fail (it does not on valid input), the
/// text itself, which reads back as well.
pub fn compress(json: &str) -> Vec<u8> {
    let stored = match split(json) {
        Some(parts) => COMPRESSOR.with(|cctx| {
            // The dictionary is loaded per call, with tables sized for the value:
            // one prepared once is copied whole into the context on every call
            // instead (measured: 47 against about 100 us a result).
            let mut frame = Vec::with_capacity(zstd::zstd_safe::compress_bound(parts.len()));
            let done =
                cctx.borrow_mut()
                    .compress_using_dict(&mut frame, &parts, DICTIONARY_1, LEVEL);
            done.ok().map(|_| with_format(SPLIT_DICT_1, frame))
        }),
        None => zstd::bulk::compress(json.as_bytes(), LEVEL)
            .ok()
            .map(|frame| with_format(ZSTD_TEXT, frame)),
    };
    stored.unwrap_or_else(|| json.as_bytes().to_vec())
}

/// What format 2 compresses (public for the dictionary's generator and the
/// measurements): `None` where the text does not split.
pub fn split_numbers(json: &str) -> Option<Vec<u8>> {
    split(json)
}

/// Why a stored value does not read back.
#[derive(Debug, thiserror::Error)]
#[error("a stored result does not decode: {0}")]
pub struct CompactError(String);

/// The JSON text of a stored value, whatever format wrote it.
pub fn decompress(stored: &[u8]) -> Result<String, CompactError> {
    let bad = |e: &dyn std::fmt::Display| CompactError(e.to_string());
    let (format, frame) = match stored.split_first() {
        Some((&f, rest)) if f < 0x09 => (f, rest),
        _ => return String::from_utf8(stored.to_vec()).map_err(|e| bad(&e)),
    };
    let len = match zstd::zstd_safe::get_frame_content_size(frame) {
        Ok(Some(n)) if n <= MAX_RESULT_BYTES => n as usize,
        _ => return Err(bad(&"no content size in the frame")),
    };
    match format {
        ZSTD_TEXT => {
            let text = zstd::bulk::decompress(frame, len).map_err(|e| bad(&e))?;
            String::from_utf8(text).map_err(|e| bad(&e))
        }
        SPLIT_DICT_1 => {
            let parts = DECOMPRESSOR
                .with(|cell| {
                    let mut cell = cell.borrow_mut();
                    if cell.is_none() {
                        *cell = Some(Decompressor::with_prepared_dictionary(&DECODE_1)?);
                    }
                    cell.as_mut().expect("set above").decompress(frame, len)
                })
                .map_err(|e| bad(&e))?;
            join(&parts).ok_or_else(|| bad(&"the parts do not join"))
        }
        f => Err(bad(&format!("unknown format byte {f}"))),
    }
}

/// In a split value's skeleton, where a number stood: a float or an integer.
/// JSON text holds neither byte.
const FLOAT: u8 = 1;
const INT: u8 = 2;

/// Floats looked back over for the same value (a path's `x` is often its `y`).
const FLOAT_HISTORY: usize = 15;

/// `tok` as an integer that prints back as `tok` (no `+`, `-0` or leading 0).
fn as_int(tok: &str) -> Option<i64> {
    let digits = tok.strip_prefix('-').unwrap_or(tok).as_bytes();
    let canonical = match digits {
        [b'0'] => tok.len() == 1,
        [b'1'..=b'9', rest @ ..] => rest.iter().all(u8::is_ascii_digit),
        _ => false,
    };
    if canonical { tok.parse().ok() } else { None }
}

/// `tok` as an f64 whose shortest text (serde_json's, ryu) is `tok`.
fn as_float(tok: &str) -> Option<f64> {
    let v: f64 = tok.parse().ok()?;
    (v.is_finite() && ryu::Buffer::new().format_finite(v) == tok).then_some(v)
}

fn put_varint(out: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        out.push(v as u8 | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

fn varint(b: &[u8], at: &mut usize) -> Option<u64> {
    let mut v = 0u64;
    for shift in (0..64).step_by(7) {
        let byte = *b.get(*at)?;
        *at += 1;
        v |= u64::from(byte & 0x7f) << shift;
        if byte < 0x80 {
            return Some(v);
        }
    }
    None
}

/// What both directions keep while they walk the skeleton: the floats seen last,
/// and the last integer after each context (the up to 6 skeleton bytes before
/// it), so that a column of integers (a path's cell rows) travels as steps.
#[derive(Default)]
struct Walk {
    floats: [u64; FLOAT_HISTORY],
    seen: usize,
    /// (context, last integer): a result has a handful of contexts.
    ints: Vec<(u64, i64)>,
}

impl Walk {
    /// How far back `bits` was seen (1 = the float before), if it was.
    fn back(&self, bits: u64) -> Option<usize> {
        (1..=FLOAT_HISTORY.min(self.seen))
            .find(|&k| self.floats[(self.seen - k) % FLOAT_HISTORY] == bits)
    }

    fn float(&mut self, bits: u64) {
        self.floats[self.seen % FLOAT_HISTORY] = bits;
        self.seen += 1;
    }

    /// The integer last seen after `context`, replaced by `now`.
    fn int(&mut self, context: &[u8], now: i64) -> i64 {
        let key = context
            .iter()
            .fold(context.len() as u64, |k, &c| k << 8 | u64::from(c));
        match self.ints.iter_mut().find(|(k, _)| *k == key) {
            Some((_, last)) => std::mem::replace(last, now),
            None => {
                self.ints.push((key, now));
                0
            }
        }
    }
}

/// The skeleton bytes since the last number, at most 6.
fn context(skel: &[u8], since: usize) -> &[u8] {
    &skel[since.max(skel.len().saturating_sub(6))..]
}

/// The JSON text with its numbers taken out: the skeleton (keys, punctuation and
/// strings, each number a marker byte), then for each float a tag (0: new, else
/// how many floats back the same one was), the new floats as 8 bytes, and the
/// integers as varint steps. As text a float's 17 digits cost zstd 8-9 bytes;
/// as bits about 6, and a repeat one. `None` for text that does not come apart
/// and back exactly.
fn split(json: &str) -> Option<Vec<u8>> {
    let b = json.as_bytes();
    if b.iter().any(|&c| c == FLOAT || c == INT) {
        return None;
    }
    let mut skel = Vec::with_capacity(b.len() / 2);
    let (mut tags, mut floats, mut ints) = (Vec::new(), Vec::new(), Vec::new());
    let mut walk = Walk::default();
    let (mut i, mut in_string, mut since) = (0, false, 0);
    while i < b.len() {
        let c = b[i];
        if in_string {
            skel.push(c);
            match c {
                b'\\' => {
                    skel.extend(b.get(i + 1));
                    i += 2;
                    continue;
                }
                b'"' => in_string = false,
                _ => {}
            }
            i += 1;
        } else if c == b'-' || c.is_ascii_digit() {
            let start = i;
            i += 1;
            while i < b.len() && matches!(b[i], b'0'..=b'9' | b'.' | b'e' | b'E' | b'+' | b'-') {
                i += 1;
            }
            let tok = &json[start..i];
            if let Some(v) = as_int(tok) {
                let step = v.wrapping_sub(walk.int(context(&skel, since), v));
                put_varint(&mut ints, ((step << 1) ^ (step >> 63)) as u64);
                skel.push(INT);
            } else if let Some(v) = as_float(tok) {
                let bits = v.to_bits();
                match walk.back(bits) {
                    Some(k) => tags.push(k as u8),
                    None => {
                        tags.push(0);
                        floats.extend_from_slice(&bits.to_be_bytes());
                    }
                }
                walk.float(bits);
                skel.push(FLOAT);
            } else {
                skel.extend_from_slice(tok.as_bytes());
                continue;
            }
            since = skel.len();
        } else {
            in_string = c == b'"';
            skel.push(c);
            i += 1;
        }
    }
    let mut out = Vec::with_capacity(skel.len() + tags.len() + floats.len() + ints.len() + 15);
    put_varint(&mut out, skel.len() as u64);
    put_varint(&mut out, tags.len() as u64);
    put_varint(&mut out, floats.len() as u64 / 8);
    out.extend_from_slice(&skel);
    out.extend_from_slice(&tags);
    out.extend_from_slice(&floats);
    out.extend_from_slice(&ints);
    // Whatever the text, what is stored reads back as exactly that text.
    (join(&out).as_deref() == Some(json)).then_some(out)
}

/// The JSON text of a [`split`] value.
fn join(v: &[u8]) -> Option<String> {
    let mut at = 0;
    let skel_len = usize::try_from(varint(v, &mut at)?).ok()?;
    let n_tags = usize::try_from(varint(v, &mut at)?).ok()?;
    let n_new = usize::try_from(varint(v, &mut at)?).ok()?;
    let mut take = |n: usize| -> Option<&[u8]> {
        let part = v.get(at..at.checked_add(n)?)?;
        at += n;
        Some(part)
    };
    let skel = take(skel_len)?;
    let tags = take(n_tags)?;
    let mut new = take(n_new.checked_mul(8)?)?.chunks_exact(8);
    let mut ints_at = at;
    let (mut out, mut tag) = (Vec::with_capacity(skel.len() * 3), tags.iter());
    let (mut walk, mut since) = (Walk::default(), 0);
    let (mut ryu, mut itoa) = (ryu::Buffer::new(), itoa::Buffer::new());
    for (j, &c) in skel.iter().enumerate() {
        match c {
            FLOAT => {
                let bits = match *tag.next()? {
                    0 => u64::from_be_bytes(new.next()?.try_into().ok()?),
                    k => walk.floats[walk.seen.checked_sub(usize::from(k))? % FLOAT_HISTORY],
                };
                walk.float(bits);
                out.extend_from_slice(ryu.format(f64::from_bits(bits)).as_bytes());
                since = j + 1;
            }
            INT => {
                let z = varint(v, &mut ints_at)?;
                let step = ((z >> 1) as i64) ^ -((z & 1) as i64);
                let key = context(&skel[..j], since);
                let now = walk.int(key, 0).wrapping_add(step);
                walk.int(key, now);
                out.extend_from_slice(itoa.format(now).as_bytes());
                since = j + 1;
            }
            c => out.push(c),
        }
    }
    (tag.next().is_none() && new.next().is_none() && ints_at == v.len()).then_some(())?;
    String::from_utf8(out).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_read_back_as_the_text_that_was_stored() {
        let long = format!("{{\"a\":[{}]}}", vec!["1.0625"; 5000].join(","));
        for json in [
            "{}",
            "[]",
            "{\"path\":{\"cost\":1.5,\"points\":[[0.5,0.5,1.25],[0.5,-0.5,1e-7]]},\"é\":\"ü\"}",
            // Digits in strings and escapes stay put; integers of every size.
            "{\"id\":\"sha256:12ab\\\"3.5\",\"n\":[0,-1,9223372036854775807,-9223372036854775808]}",
            "{\"x\":[1.7976931348623157e308,5e-324,-0.0,123456789.125,0.30000000000000004]}",
            &long,
        ] {
            let stored = compress(json);
            assert_eq!(stored[0], SPLIT_DICT_1, "{json}");
            assert_eq!(decompress(&stored).unwrap(), json);
        }
        assert!(compress(&long).len() * 50 < long.len());
    }

    /// Text whose numbers would not print back the same (not what serde_json
    /// writes) is kept as zstd of the text; it reads back all the same.
    #[test]
    fn numbers_that_would_print_otherwise_are_kept_as_text() {
        for json in [
            "{\"a\":1.50}",
            "{\"a\":1E5,\"b\":-0,\"c\":007}",
            "{\"big\":18446744073709551616}",
            "[1.0, 2.0]",
            "not json 12.5 at all \u{1}",
        ] {
            let stored = compress(json);
            assert_eq!(decompress(&stored).unwrap(), json, "{json}");
        }
        assert_eq!(compress("{\"a\":1E5}")[0], SPLIT_DICT_1);
        assert_eq!(compress("x \u{1}")[0], ZSTD_TEXT);
    }

    /// A path's `[x, y, z]` with `x == y`, and cell rows that step by one: the
    /// repeat and the steps cost next to nothing.
    #[test]
    fn repeats_and_steps_are_cheap() {
        let cells: Vec<String> = (0..500).map(|i| format!("[{i},{}]", 7 * i)).collect();
        let ints = format!("{{\"cells\":[{}]}}", cells.join(","));
        // Per cell 6 skeleton bytes (`[`, `,`, `]`, `,` and two markers) and a
        // byte a step, where the values would take two.
        let parts = split(&ints).unwrap();
        assert!(parts.len() <= 500 * (6 + 2) + 20, "{} B", parts.len());
        let xy: Vec<String> = (0..500)
            .map(|i| {
                let x = f64::from(i) * 0.505_050_505_050_505_1;
                format!("[{x},{x},1.5]")
            })
            .collect();
        let floats = format!("[{}]", xy.join(","));
        // Per point 8 skeleton bytes, 3 tags and one new float: `y` repeats `x`,
        // and 1.5 the one three back.
        let parts = split(&floats).unwrap();
        assert!(parts.len() <= 500 * (8 + 3 + 8) + 20, "{} B", parts.len());
        assert_eq!(join(&parts).unwrap(), floats);
    }

    /// Rows written before compaction hold JSON text; format 1 reads too.
    #[test]
    fn older_formats_read() {
        let json = "{\"stats\":{\"expanded\":12}}";
        assert_eq!(decompress(json.as_bytes()).unwrap(), json);
        assert_eq!(decompress(b" [1]").unwrap(), " [1]");
        let mut text = vec![ZSTD_TEXT];
        text.extend(zstd::bulk::compress(json.as_bytes(), 3).unwrap());
        assert_eq!(decompress(&text).unwrap(), json);
    }

    #[test]
    fn damaged_values_are_errors_not_panics() {
        let good = compress("{\"a\":[1,2,3,4,5,6,7,8,9],\"b\":[0.1,0.1,0.2]}");
        for bad in [
            vec![SPLIT_DICT_1],
            vec![7, 1, 2, 3],
            good[..good.len() - 2].to_vec(),
            vec![0xff, 0xfe],
        ] {
            assert!(decompress(&bad).is_err(), "{bad:?}");
        }
        // Parts that do not add up: every cut and every byte changed.
        let parts = split("{\"a\":[1,2,3],\"b\":[0.1,0.1,0.2]}").unwrap();
        for cut in 0..parts.len() {
            let _ = join(&parts[..cut]);
        }
        for k in 0..parts.len() {
            let mut p = parts.clone();
            p[k] ^= 0x5a;
            let _ = join(&p);
        }
    }
}
