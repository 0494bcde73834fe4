//! A grid map's image as 8-bit grey cells: PNG through the `png` crate, and PGM (P5 binary and
//! P2 ASCII, maxval 1 to 65535) read here. Sizes are checked from the header, before any pixel is
//! allocated.
//!
//! Grey is what `image` 0.25's `to_luma8` made of each kind, bit for bit, so that every map reads
//! as it did when that crate decoded them: a PGM's samples scaled to 255 (or 65535) in f32 and
//! rounded, 16 bits to 8 by `(v + 128) / 257`, alpha dropped, and colour weighed by the Rec. 709
//! luma coefficients in f32. Other netpbm kinds (PBM, PPM, PAM) are refused, naming what they are.

use std::io::{BufRead, ErrorKind, Read, Seek, SeekFrom};

use super::grid::MAX_GRID_SIDE;

/// The most bytes a decoded image may take before it is converted to grey: a grid at the cap,
/// four bytes a cell (an 8-bit RGBA PNG's).
const MAX_DECODED_BYTES: u64 = 4 * (MAX_GRID_SIDE as u64) * (MAX_GRID_SIDE as u64);

/// The f32 luma weights of Rec. 709 (sRGB) primaries under D65, as moxcms derives them for
/// `image`'s grey conversion (not the rounded 0.2126, 0.7152, 0.0722), summed in this order
/// without fused multiply-adds, as `image` does on a baseline x86-64 build.
const LUMA: [f32; 3] = [0.212_647_84, 0.715_179_2, 0.072_173_04];

/// An image's cells as 8-bit grey, row-major from the top row.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct GreyImage {
    pub(crate) width: u32,
    pub(crate) height: u32,
    pub(crate) cells: Vec<u8>,
}

/// Why an image was not read; grid.rs names the file around the message.
#[derive(Debug)]
pub(crate) enum ImageError {
    /// The bytes could not be read (an I/O error other than their end).
    Io(std::io::Error),
    /// The bytes are not a grid image, or not one within the limits: a one-line message.
    Invalid(String),
}

impl From<std::io::Error> for ImageError {
    fn from(e: std::io::Error) -> Self {
        ImageError::Io(e)
    }
}

type ImageResult<T> = std::result::Result<T, ImageError>;

fn invalid<T>(message: impl Into<String>) -> ImageResult<T> {
    Err(ImageError::Invalid(message.into()))
}

fn too_large<T>() -> ImageResult<T> {
    invalid(format!(
        "the image is larger than {MAX_GRID_SIDE} x {MAX_GRID_SIDE} cells, the most a grid map may have"
    ))
}

fn undecodable<T>(why: impl std::fmt::Display) -> ImageResult<T> {
    invalid(format!("cannot decode the image: {why}"))
}

/// The PNG or PGM image `reader` holds from its current position, as grey cells; the format is
/// told by its first bytes, whatever the file is named.
pub(crate) fn read_grey<R: BufRead + Seek>(mut reader: R) -> ImageResult<GreyImage> {
    let start = reader.stream_position()?;
    let mut magic = [0u8; 8];
    let n = read_up_to(&mut reader, &mut magic)?;
    let magic = &magic[..n];
    if magic == PNG_SIGNATURE {
        reader.seek(SeekFrom::Start(start))?;
        return read_png(reader);
    }
    reader.seek(SeekFrom::Start(start + 2.min(n as u64)))?;
    match magic.get(..2) {
        Some(b"P5") => read_pgm(reader, Samples::Binary),
        Some(b"P2") => read_pgm(reader, Samples::Ascii),
        Some(b"P1" | b"P4") => refuse_netpbm("a PBM (bitmap)"),
        Some(b"P3" | b"P6") => refuse_netpbm("a PPM (colour)"),
        Some(b"P7") => refuse_netpbm("a PAM"),
        _ => invalid("not a PGM or PNG image (the formats a grid map is read from)"),
    }
}

const PNG_SIGNATURE: &[u8] = b"\x89PNG\r\n\x1a\n";

fn refuse_netpbm<T>(kind: &str) -> ImageResult<T> {
    invalid(format!(
        "{kind} image; a grid map's image is a PGM (P2 or P5) or a PNG: convert it to grey \
         (e.g. `pnmtopng` or `ppmtopgm`)"
    ))
}

/// Reads until `buf` is full or the input ends; how many bytes were read.
fn read_up_to(reader: &mut impl Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match reader.read(&mut buf[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(n)
}

fn check_sides(width: u32, height: u32) -> ImageResult<()> {
    if width > MAX_GRID_SIDE || height > MAX_GRID_SIDE {
        return too_large();
    }
    Ok(())
}

// ---- PNG ----

fn read_png<R: BufRead + Seek>(reader: R) -> ImageResult<GreyImage> {
    let mut decoder = png::Decoder::new_with_limits(
        reader,
        png::Limits {
            bytes: MAX_DECODED_BYTES as usize,
        },
    );
    // Text chunks are parsed (and a broken one refused), as `image` had them.
    decoder.set_ignore_text_chunk(false);
    let info = decoder.read_header_info().or_else(png_error)?;
    check_sides(info.width, info.height)?;
    // Palettes to RGB(A), transparency to alpha, 1, 2 and 4 bits to 8; 16 bits stay 16.
    decoder.set_transformations(png::Transformations::EXPAND);
    let mut reader = decoder.read_info().or_else(png_error)?;
    let (width, height) = reader.info().size();
    let Some(size) = reader.output_buffer_size() else {
        return too_large();
    };
    if size as u64 > MAX_DECODED_BYTES {
        return too_large();
    }
    let mut buf = vec![0u8; size];
    reader.next_frame(&mut buf).or_else(png_error)?;
    let (colour, depth) = reader.output_color_type();
    let cells = width as usize * height as usize;
    use png::{BitDepth::Eight, BitDepth::Sixteen, ColorType::*};
    let grey = match (colour, depth) {
        (Grayscale, Eight) => {
            buf.truncate(cells);
            buf
        }
        (Grayscale, Sixteen) => buf.chunks_exact(2).map(wide_to_grey).collect(),
        (GrayscaleAlpha, Eight) => buf.chunks_exact(2).map(|la| la[0]).collect(),
        (GrayscaleAlpha, Sixteen) => buf.chunks_exact(4).map(wide_to_grey).collect(),
        (Rgb, Eight) => buf.chunks_exact(3).map(luma8).collect(),
        (Rgba, Eight) => buf.chunks_exact(4).map(luma8).collect(),
        (Rgb, Sixteen) => buf.chunks_exact(6).map(luma16).collect(),
        (Rgba, Sixteen) => buf.chunks_exact(8).map(luma16).collect(),
        (colour, depth) => {
            return undecodable(format!(
                "a PNG of {colour:?} at {depth:?} bits, which the decoder did not expand"
            ));
        }
    };
    debug_assert_eq!(grey.len(), cells);
    Ok(GreyImage {
        width,
        height,
        cells: grey,
    })
}

fn png_error<T>(e: png::DecodingError) -> ImageResult<T> {
    match e {
        png::DecodingError::LimitsExceeded => too_large(),
        png::DecodingError::IoError(e) if e.kind() == ErrorKind::UnexpectedEof => {
            undecodable("the PNG stops before its end")
        }
        png::DecodingError::IoError(e) => Err(ImageError::Io(e)),
        e => undecodable(e),
    }
}

/// A 16-bit sample (big-endian, the first two bytes) to 8 bits, rounded to nearest.
fn wide_to_grey(be: &[u8]) -> u8 {
    narrow(u16::from_be_bytes([be[0], be[1]]))
}

fn narrow(v: u16) -> u8 {
    ((u32::from(v) + 128) / 257) as u8
}

/// Grey of 8-bit RGB (a fourth channel, alpha, is ignored).
fn luma8(px: &[u8]) -> u8 {
    const SCALE: f32 = 1.0 / u8::MAX as f32;
    luma([px[0], px[1], px[2]].map(|c| c as f32 * SCALE))
}

/// Grey of 16-bit big-endian RGB (a fourth channel, alpha, is ignored).
fn luma16(px: &[u8]) -> u8 {
    const SCALE: f32 = 1.0 / u16::MAX as f32;
    luma([0, 2, 4].map(|i| u16::from_be_bytes([px[i], px[i + 1]]) as f32 * SCALE))
}

fn luma(rgb: [f32; 3]) -> u8 {
    let mut y = 0.0f32;
    for (c, k) in rgb.into_iter().zip(LUMA) {
        y += c * k;
    }
    // `as` saturates: below 0 to 0, above 255 to 255.
    (y * u8::MAX as f32).round() as u8
}

// ---- PGM ----

#[derive(Clone, Copy, PartialEq)]
enum Samples {
    Binary,
    Ascii,
}

fn is_space(b: u8) -> bool {
    matches!(b, b' ' | b'\t' | b'\n' | b'\r' | b'\x0b' | b'\x0c')
}

/// One byte, or None at the end of the input.
fn next_byte(reader: &mut impl BufRead) -> ImageResult<Option<u8>> {
    let buf = loop {
        match reader.fill_buf() {
            Ok(buf) => break buf,
            Err(e) if e.kind() == ErrorKind::Interrupted => {}
            Err(e) => return Err(e.into()),
        }
    };
    let Some(&b) = buf.first() else {
        return Ok(None);
    };
    reader.consume(1);
    Ok(Some(b))
}

/// The header's next number (its `what`), after whitespace and `#` comments (to the end of the
/// line); the one whitespace byte that ends it is consumed, so that after the maxval the reader
/// is at the first sample.
fn header_number(reader: &mut impl BufRead, what: &str) -> ImageResult<u32> {
    let bad = |why: &str| undecodable(format!("the PGM header's {what} {why}"));
    let mut value: Option<u32> = None;
    loop {
        let byte = next_byte(reader)?;
        match (byte, value) {
            (None, None) => return bad("is missing (the file ends first)"),
            (None, Some(v)) => return Ok(v),
            (Some(b), Some(v)) if is_space(b) => return Ok(v),
            (Some(b), None) if is_space(b) => {}
            // A comment runs to the end of its line and separates like whitespace (netpbm's
            // rule), so one right after the maxval ends the header with its line.
            (Some(b'#'), v) => {
                loop {
                    match next_byte(reader)? {
                        None if v.is_none() => {
                            return bad("is missing (the file ends in a comment)");
                        }
                        None | Some(b'\n' | b'\r') => break,
                        Some(_) => {}
                    }
                }
                if let Some(v) = v {
                    return Ok(v);
                }
            }
            (Some(b @ b'0'..=b'9'), v) => {
                let digit = u32::from(b - b'0');
                match v
                    .unwrap_or(0)
                    .checked_mul(10)
                    .and_then(|v| v.checked_add(digit))
                {
                    Some(v) => value = Some(v),
                    None => return bad("is too large"),
                }
            }
            (Some(b), _) => {
                return bad(&format!(
                    "is not a number (byte {})",
                    std::ascii::escape_default(b)
                ));
            }
        }
    }
}

fn read_pgm(mut reader: impl BufRead, samples: Samples) -> ImageResult<GreyImage> {
    let width = header_number(&mut reader, "width")?;
    let height = header_number(&mut reader, "height")?;
    let maxval = header_number(&mut reader, "maxval")?;
    if !(1..=u32::from(u16::MAX)).contains(&maxval) {
        return undecodable(format!("the PGM's maxval is {maxval}, not 1 to 65535"));
    }
    check_sides(width, height)?;
    let cells = width as usize * height as usize;
    let wide = maxval > u32::from(u8::MAX);
    let grey = scale_table(maxval);
    let mut out = vec![0u8; cells];
    let truncated = |done: usize| {
        undecodable(format!(
            "the PGM's samples stop after {done} of its {width} x {height} cells"
        ))
    };
    match samples {
        Samples::Binary if !wide => {
            let done = read_up_to(&mut reader, &mut out)?;
            if done < cells {
                return truncated(done);
            }
            if maxval != u32::from(u8::MAX) {
                out.iter_mut().for_each(|v| *v = grey[usize::from(*v)]);
            }
        }
        Samples::Binary => {
            let mut chunk = vec![0u8; 1 << 16];
            let mut done = 0;
            while done < cells {
                let want = (2 * (cells - done)).min(chunk.len());
                let got = read_up_to(&mut reader, &mut chunk[..want])?;
                for be in chunk[..got].chunks_exact(2) {
                    out[done] = grey[usize::from(u16::from_be_bytes([be[0], be[1]]))];
                    done += 1;
                }
                if got < want {
                    return truncated(done);
                }
            }
        }
        Samples::Ascii => {
            let limit = if wide { u16::MAX } else { u16::from(u8::MAX) };
            for (done, cell) in out.iter_mut().enumerate() {
                match ascii_sample(&mut reader, limit)? {
                    Some(v) => *cell = grey[usize::from(v)],
                    None => return truncated(done),
                }
            }
        }
    }
    Ok(GreyImage {
        width,
        height,
        cells: out,
    })
}

/// The grey of every sample value up to 8 or 16 bits under `maxval`: scaled to 255 (or 65535)
/// by an f32 factor and rounded, saturating for samples above the maxval, then 16 bits narrowed
/// to 8.
fn scale_table(maxval: u32) -> Vec<u8> {
    if maxval <= u32::from(u8::MAX) {
        let factor = f32::from(u8::MAX) / maxval as f32;
        (0..=u8::MAX)
            .map(|v| {
                if maxval == u32::from(u8::MAX) {
                    v
                } else {
                    (f32::from(v) * factor).round() as u8
                }
            })
            .collect()
    } else {
        let factor = f32::from(u16::MAX) / maxval as f32;
        (0..=u16::MAX)
            .map(|v| {
                let v = if maxval == u32::from(u16::MAX) {
                    v
                } else {
                    (f32::from(v) * factor).round() as u16
                };
                narrow(v)
            })
            .collect()
    }
}

/// A P2 sample: digits between whitespace, at most `limit`; None at the end of the input.
fn ascii_sample(reader: &mut impl BufRead, limit: u16) -> ImageResult<Option<u16>> {
    let mut value: Option<u16> = None;
    loop {
        let byte = next_byte(reader)?;
        match (byte, value) {
            (None, v) => return Ok(v),
            (Some(b), None) if is_space(b) => {}
            (Some(b), Some(v)) if is_space(b) => return Ok(Some(v)),
            (Some(b @ b'0'..=b'9'), v) => {
                let digit = u16::from(b - b'0');
                match v
                    .unwrap_or(0)
                    .checked_mul(10)
                    .and_then(|v| v.checked_add(digit))
                {
                    Some(v) if v <= limit => value = Some(v),
                    _ => return undecodable(format!("a P2 sample is more than {limit}")),
                }
            }
            (Some(b), _) => {
                return undecodable(format!(
                    "a P2 sample is not a number (byte {})",
                    std::ascii::escape_default(b)
                ));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use std::io::Cursor;
    use std::path::{Path, PathBuf};

    use super::*;

    fn fixtures() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/grid_images")
    }

    fn decode(bytes: &[u8]) -> ImageResult<GreyImage> {
        read_grey(Cursor::new(bytes))
    }

    /// `NAME.grey.pgm` beside each fixture image: an 8-bit P5 of the grey that `image` 0.25's
    /// `decode` and `into_luma8` (the grid maps' decoder before this module) made of it.
    fn expected(path: &Path) -> GreyImage {
        let bytes = std::fs::read(path).unwrap();
        let header_end = bytes
            .iter()
            .enumerate()
            .filter(|(_, b)| **b == b'\n')
            .nth(2)
            .unwrap()
            .0;
        let header = std::str::from_utf8(&bytes[..header_end]).unwrap();
        let fields: Vec<&str> = header.split_whitespace().collect();
        assert_eq!((fields[0], fields[3]), ("P5", "255"), "{}", path.display());
        GreyImage {
            width: fields[1].parse().unwrap(),
            height: fields[2].parse().unwrap(),
            cells: bytes[header_end + 1..].to_vec(),
        }
    }

    #[test]
    fn every_fixture_image_decodes_to_the_grey_the_image_crate_made_of_it() {
        let mut names = Vec::new();
        for entry in std::fs::read_dir(fixtures()).unwrap() {
            let path = entry.unwrap().path();
            let name = path.file_name().unwrap().to_str().unwrap().to_string();
            let Some(stem) = name
                .strip_suffix(".png")
                .or_else(|| name.strip_suffix(".pgm"))
            else {
                continue;
            };
            if stem.ends_with(".grey") {
                continue;
            }
            let got =
                decode(&std::fs::read(&path).unwrap()).unwrap_or_else(|e| panic!("{name}: {e:?}"));
            let want = expected(&fixtures().join(format!("{stem}.grey.pgm")));
            assert_eq!((got.width, got.height), (want.width, want.height), "{name}");
            let differ = got.cells.iter().zip(&want.cells).filter(|(a, b)| a != b);
            assert_eq!(differ.count(), 0, "{name}: cells differ");
            assert_eq!(got.cells.len(), want.cells.len(), "{name}");
            names.push(name);
        }
        names.sort();
        // Every PGM kind (P5, P2; 8 and 16 bits; maxvals below 255, 65535 and just above 255)
        // and every PNG colour type after expansion, from 1 to 16 bits, with and without alpha
        // or transparency, palette and interlaced.
        assert_eq!(names.len(), 25, "{names:?}");
    }

    fn refused(bytes: &[u8]) -> String {
        match decode(bytes) {
            Ok(image) => panic!("decoded {} x {}", image.width, image.height),
            Err(ImageError::Io(e)) => panic!("an I/O error from memory: {e}"),
            Err(ImageError::Invalid(message)) => {
                assert_eq!(message.lines().count(), 1, "{message}");
                message
            }
        }
    }

    #[test]
    fn truncated_pgms_and_bad_headers_are_refused_in_one_line_saying_what_is_wrong() {
        let cases: &[(&[u8], &str)] = &[
            (
                b"P5\n6 4\n255\nab",
                "samples stop after 2 of its 6 x 4 cells",
            ),
            (
                b"P5\n2 2\n1000\n\x00\x01\x00\x02\x00",
                "stop after 2 of its 2 x 2",
            ),
            (b"P2\n2 2\n255\n1 2 3", "stop after 3 of its 2 x 2"),
            (b"P5\n6 4\n0\n", "maxval is 0, not 1 to 65535"),
            (b"P5\n6 4\n65536\n", "maxval is 65536"),
            (b"P5\n16385 1\n255\n", "larger than 16384 x 16384 cells"),
            (b"P2\n1 16385\n255\n", "larger than 16384 x 16384 cells"),
            (b"P5\n6 -4\n255\n", "height is not a number (byte -)"),
            (b"P5\n6 4x\n255\n", "height is not a number (byte x)"),
            (b"P5\n6", "height is missing"),
            (b"P5\n6 4 # no maxval", "maxval is missing"),
            (b"P5\n99999999999 4\n255\n", "width is too large"),
            (b"P2\n2 2\n255\n1 2 3 256", "a P2 sample is more than 255"),
            (
                b"P2\n2 2\n65535\n1 2 3 65536",
                "a P2 sample is more than 65535",
            ),
            (
                b"P2\n2 2\n255\n1 2 # 4",
                "a P2 sample is not a number (byte #)",
            ),
            (b"P6\n1 1\n255\nabc", "a PPM (colour) image"),
            (b"P1\n2 1\n0 1\n", "a PBM (bitmap) image"),
            (b"P7\nWIDTH 1\n", "a PAM image"),
            (b"BM\x00\x00", "not a PGM or PNG image"),
            (b"", "not a PGM or PNG image"),
            (b"P", "not a PGM or PNG image"),
            (b"\x89PNG\r\n\x1a\n", "the PNG stops before its end"),
        ];
        for (bytes, needle) in cases {
            let message = refused(bytes);
            assert!(
                message.contains(needle),
                "{:?}: `{needle}` missing from: {message}",
                String::from_utf8_lossy(bytes)
            );
        }
    }

    /// A PNG's signature and header for `width x height` cells, and one chunk of image data
    /// (an empty zlib stream: the decoder reads the header and sizes its output before it).
    fn png_header(
        width: u32,
        height: u32,
        colour: png::ColorType,
        depth: png::BitDepth,
    ) -> Vec<u8> {
        let mut bytes = Vec::new();
        let mut encoder = png::Encoder::new(&mut bytes, width, height);
        encoder.set_color(colour);
        encoder.set_depth(depth);
        let mut writer = encoder.write_header().unwrap();
        let empty_zlib = [0x78, 0x01, 0x03, 0x00, 0x00, 0x00, 0x00, 0x01];
        writer.write_chunk(png::chunk::IDAT, &empty_zlib).unwrap();
        drop(writer);
        bytes
    }

    #[test]
    fn truncated_and_oversized_pngs_are_refused_in_one_line_before_their_pixels_are_allocated() {
        let grey8 = std::fs::read(fixtures().join("grey8.png")).unwrap();
        for cut in [8, 20, 33, 40, grey8.len() - 13] {
            let message = refused(&grey8[..cut]);
            assert!(
                message.starts_with("cannot decode the image: "),
                "{cut}: {message}"
            );
        }
        use png::{BitDepth, ColorType};
        for (w, h) in [(16_385, 1), (1, 16_385)] {
            let message = refused(&png_header(w, h, ColorType::Grayscale, BitDepth::Eight));
            assert!(
                message.contains("larger than 16384 x 16384 cells"),
                "{message}"
            );
        }
        // At the side cap, 16-bit RGBA would take 2 GiB: over the 1 GiB a decoded image may.
        let message = refused(&png_header(
            16_384,
            16_384,
            ColorType::Rgba,
            BitDepth::Sixteen,
        ));
        assert!(
            message.contains("larger than 16384 x 16384 cells"),
            "{message}"
        );
    }

    #[test]
    fn pgm_header_comments_and_whitespace_separate_fields_as_netpbm_reads_them() {
        let read = |bytes: &[u8]| decode(bytes).unwrap_or_else(|e| panic!("{e:?}"));
        let want = GreyImage {
            width: 2,
            height: 1,
            cells: vec![7, 200],
        };
        assert_eq!(read(b"P5\n2 1\n255\n\x07\xc8"), want);
        assert_eq!(read(b"P5 2 1 255 \x07\xc8 and trailing bytes"), want);
        assert_eq!(read(b"P5\r\n#c\r\n2\t#w\n1#h\n255\r\x07\xc8"), want);
        // A comment right after the maxval ends the header with its line.
        assert_eq!(read(b"P5\n2 1\n255# the raster follows\n\x07\xc8"), want);
        assert_eq!(read(b"P2\n# c\n2 1 255\n  7\n\n200"), want);
    }
}
