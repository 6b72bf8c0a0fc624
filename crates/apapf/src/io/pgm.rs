//! Netpbm grayscale images (PGM), binary `P5` and plain `P2`, maxval up to 65535 —
//! the image format of ROS map_server maps. Hand-written (about 100 lines) rather
//! than pulling an image crate: the format is a text header and a raster.

use super::grid::GridLimits;
use crate::error::{Error, Result};

/// A grayscale image: row-major, row 0 at the *top* (as stored in the file).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct GrayImage {
    pub width: usize,
    pub height: usize,
    /// Value of white (1..=65535).
    pub maxval: u16,
    pub pixels: Vec<u16>,
}

impl GrayImage {
    /// Pixel at column `x`, row `y` from the top.
    pub fn get(&self, x: usize, y: usize) -> u16 {
        self.pixels[y * self.width + x]
    }
}

struct Header<'a> {
    bytes: &'a [u8],
    pos: usize,
}

impl Header<'_> {
    /// Next whitespace-separated token, skipping `#` comments.
    fn token(&mut self, what: &str) -> Result<&str> {
        loop {
            while self.pos < self.bytes.len() && self.bytes[self.pos].is_ascii_whitespace() {
                self.pos += 1;
            }
            if self.pos < self.bytes.len() && self.bytes[self.pos] == b'#' {
                while self.pos < self.bytes.len() && self.bytes[self.pos] != b'\n' {
                    self.pos += 1;
                }
                continue;
            }
            break;
        }
        let start = self.pos;
        while self.pos < self.bytes.len() && !self.bytes[self.pos].is_ascii_whitespace() && self.bytes[self.pos] != b'#'
        {
            self.pos += 1;
        }
        if start == self.pos {
            return Err(Error::argument("header", format!("file ends before the {what}")));
        }
        std::str::from_utf8(&self.bytes[start..self.pos])
            .map_err(|_| Error::argument("header", format!("the {what} is not a number")))
    }

    fn number(&mut self, what: &str, max: u64) -> Result<u64> {
        let t = self.token(what)?;
        let v: u64 = t.parse().map_err(|_| Error::argument(what, format!("must be a whole number, got `{t}`")))?;
        if v > max {
            return Err(Error::argument(what, format!("must be at most {max}, got {v}")));
        }
        Ok(v)
    }
}

/// Parses a P5 or P2 PGM. The image size is checked against `limits` before the
/// raster is allocated.
///
/// # Errors
/// [`Error::Invalid`] (no origin; add it with [`Error::in_source`]) for another
/// format (PNG, PPM, PBM), a malformed header, maxval 0 or above 65535, a raster
/// shorter than the header says (truncated file), a value above maxval, or an image
/// larger than the limit.
pub fn parse_pgm(bytes: &[u8], limits: &GridLimits) -> Result<GrayImage> {
    if bytes.starts_with(b"\x89PNG") {
        return Err(Error::argument("header", "PNG images are not supported: convert the map image to PGM (P5)"));
    }
    let mut h = Header { bytes, pos: 0 };
    let magic = h.token("magic number")?.to_string();
    let plain = match magic.as_str() {
        "P5" => false,
        "P2" => true,
        "P1" | "P4" => {
            return Err(Error::argument("header", format!("{magic} is a bitmap (PBM), not a grayscale PGM (P2/P5)")))
        }
        "P3" | "P6" => {
            return Err(Error::argument(
                "header",
                format!("{magic} is a colour image (PPM), not a grayscale PGM (P2/P5)"),
            ))
        }
        _ => return Err(Error::argument("header", "not a PGM image (expected the magic number P5 or P2)")),
    };
    let width = h.number("width", u32::MAX as u64)?;
    let height = h.number("height", u32::MAX as u64)?;
    let n = limits.check(width, height)?;
    let maxval = h.number("maxval", 65535)?;
    if maxval == 0 {
        return Err(Error::argument("maxval", "must be at least 1"));
    }
    let (width, height, maxval) = (width as usize, height as usize, maxval as u16);
    let pixels = if plain {
        let mut px = Vec::with_capacity(n);
        for i in 0..n {
            let t = h.token("pixel data").map_err(|_| {
                Error::argument("pixels", format!("truncated: the header announces {n} pixels, found {i}"))
            })?;
            let v: u32 = t.parse().map_err(|_| Error::argument("pixels", format!("pixel {i}: not a number: `{t}`")))?;
            if v > maxval as u32 {
                return Err(Error::argument("pixels", format!("pixel {i}: value {v} is above maxval {maxval}")));
            }
            px.push(v as u16);
        }
        px
    } else {
        // Exactly one whitespace byte separates maxval from the raster.
        let start = h.pos + 1;
        let bpp = if maxval > 255 { 2 } else { 1 };
        let need = n * bpp;
        let have = bytes.len().saturating_sub(start);
        if have < need {
            return Err(Error::argument(
                "pixels",
                format!(
                    "truncated: the {width} x {height} header needs {need} bytes of pixel data, the file has {have}"
                ),
            ));
        }
        let raster = &bytes[start..start + need];
        let px: Vec<u16> = if bpp == 1 {
            raster.iter().map(|&b| b as u16).collect()
        } else {
            raster.chunks_exact(2).map(|c| u16::from_be_bytes([c[0], c[1]])).collect()
        };
        if let Some(i) = px.iter().position(|&v| v > maxval) {
            return Err(Error::argument("pixels", format!("pixel {i}: value {} is above maxval {maxval}", px[i])));
        }
        px
    };
    Ok(GrayImage { width, height, maxval, pixels })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn binary_and_plain_agree() {
        let lim = GridLimits::default();
        let mut p5 = b"P5\n# made by hand\n3 2\n255\n".to_vec();
        p5.extend_from_slice(&[0, 128, 255, 254, 205, 1]);
        let a = parse_pgm(&p5, &lim).unwrap();
        let b = parse_pgm(b"P2\n3 2 255\n0 128 255\n# comment\n254 205 1\n", &lim).unwrap();
        assert_eq!(a, b);
        assert_eq!(a.get(2, 0), 255);
        assert_eq!(a.get(0, 1), 254);
    }

    #[test]
    fn sixteen_bit_is_big_endian() {
        let mut p5 = b"P5 2 1 65535\n".to_vec();
        p5.extend_from_slice(&[0x12, 0x34, 0xff, 0xff]);
        let img = parse_pgm(&p5, &GridLimits::default()).unwrap();
        assert_eq!(img.pixels, vec![0x1234, 0xffff]);
    }

    #[test]
    fn malformed_images_are_explained() {
        let lim = GridLimits::default();
        let e = parse_pgm(b"P5\n4 4\n255\n\x00\x01", &lim).unwrap_err().to_string();
        assert!(e.contains("truncated") && e.contains("16 bytes"), "{e}");
        assert!(parse_pgm(b"P6\n1 1\n255\n\x00\x00\x00", &lim).unwrap_err().to_string().contains("colour"));
        assert!(parse_pgm(b"\x89PNG\r\n", &lim).unwrap_err().to_string().contains("PNG"));
        assert!(parse_pgm(b"P5\n2 x\n255\n", &lim).unwrap_err().to_string().contains("height"));
        assert!(parse_pgm(b"P5\n1 1\n70000\n", &lim).unwrap_err().to_string().contains("maxval"));
        assert!(parse_pgm(b"P2\n2 1\n10\n3 11\n", &lim).unwrap_err().to_string().contains("above maxval"));
        let e = parse_pgm(b"P5\n100000 100000\n255\n", &lim).unwrap_err().to_string();
        assert!(e.contains("limit"), "{e}");
    }
}
