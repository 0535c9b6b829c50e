//! Images: PNG (8-bit, sRGB-encoded) through the `image` crate and OpenEXR (32-bit float,
//! linear) through the `exr` crate. Pixels in memory are always linear [`Rgb`], row by row
//! from the top-left corner.

use crate::atomic::{write_atomic, WriteError};
use luxel_math::Rgb;
use std::io::{self, Cursor};
use std::path::{Path, PathBuf};

/// The relative mean squared error of `image` against `reference`, as Mitsuba 3 and the
/// rendering literature define it: the mean over all pixels and channels of
/// `(x - r)² / (r² + 0.01)` (the 0.01 keeps dark pixels from dominating). `None` when the
/// sizes differ.
#[must_use]
pub fn relative_mse(image: &LinearImage, reference: &LinearImage) -> Option<f64> {
    if image.width != reference.width
        || image.height != reference.height
        || image.pixels.len() != reference.pixels.len()
        || image.pixels.is_empty()
    {
        return None;
    }
    let sum: f64 = image
        .pixels
        .iter()
        .zip(&reference.pixels)
        .map(|(&x, &r)| relative_squared_error(x, r))
        .sum();
    Some(sum / image.pixels.len() as f64)
}

/// One pixel's term of [`relative_mse`]: the mean over its channels of
/// `(x - r)² / (r² + 0.01)`.
#[must_use]
pub fn relative_squared_error(x: Rgb, r: Rgb) -> f64 {
    x.to_array()
        .into_iter()
        .zip(r.to_array())
        .map(|(x, r)| {
            let (x, r) = (f64::from(x), f64::from(r));
            (x - r) * (x - r) / (r * r + 0.01)
        })
        .sum::<f64>()
        / 3.0
}

/// A linear-RGB image: `pixels[y * width + x]`, (0, 0) at the top left.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height` pixels, row-major from the top-left corner.
    pub pixels: Vec<Rgb>,
}

impl LinearImage {
    /// A `width` x `height` image filled with `fill`.
    #[must_use]
    pub fn new(width: u32, height: u32, fill: Rgb) -> Self {
        Self {
            width,
            height,
            pixels: vec![fill; width as usize * height as usize],
        }
    }

    /// The pixel at column `x`, row `y`. Panics outside the image.
    #[must_use]
    pub fn get(&self, x: u32, y: u32) -> Rgb {
        assert!(
            x < self.width && y < self.height,
            "pixel ({x}, {y}) outside {}x{}",
            self.width,
            self.height
        );
        self.pixels[y as usize * self.width as usize + x as usize]
    }

    fn check(&self) -> Result<(), String> {
        if self.width == 0 || self.height == 0 {
            return Err(format!(
                "image is {}x{}: both sides must be at least 1",
                self.width, self.height
            ));
        }
        if self.pixels.len() != self.width as usize * self.height as usize {
            return Err(format!(
                "image is {}x{} but has {} pixels",
                self.width,
                self.height,
                self.pixels.len()
            ));
        }
        Ok(())
    }
}

/// An image file format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImageFormat {
    /// PNG, 8 bits per channel, sRGB-encoded.
    Png,
    /// OpenEXR, 32-bit float per channel, linear.
    Exr,
}

impl ImageFormat {
    /// The format named by a path's extension (`.png`, `.exr`, any case).
    #[must_use]
    pub fn from_path(path: &Path) -> Option<Self> {
        match path.extension()?.to_str()?.to_ascii_lowercase().as_str() {
            "png" => Some(Self::Png),
            "exr" => Some(Self::Exr),
            _ => None,
        }
    }
}

/// Why an image could not be read.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ImageReadError {
    /// The file could not be opened or read.
    #[error("{}: {}", path.display(), crate::describe_io_error(source))]
    Io {
        /// The path.
        path: PathBuf,
        /// What the system said.
        source: io::Error,
    },
    /// The extension names no supported format.
    #[error("{}: unknown image format: expected .png or .exr", path.display())]
    UnknownFormat {
        /// The path.
        path: PathBuf,
    },
    /// The content could not be decoded.
    #[error("{}: cannot decode: {message}", path.display())]
    Decode {
        /// The path.
        path: PathBuf,
        /// What the decoder said.
        message: String,
    },
}

/// Writes `img` to `path` atomically as PNG or EXR, by extension.
///
/// PNG stores `srgb_encode(clamp(c, 0, 1))` rounded to 8 bits (no tone mapping: apply one
/// before if the image holds radiance above 1); EXR stores the linear values as 32-bit floats.
///
/// # Errors
/// [`WriteError`] naming the path, also for an unknown extension or an empty image.
pub fn write_image(path: &Path, img: &LinearImage) -> Result<(), WriteError> {
    match ImageFormat::from_path(path) {
        Some(ImageFormat::Png) => write_png(path, img),
        Some(ImageFormat::Exr) => write_exr(path, img),
        None => Err(WriteError::Encode {
            path: path.to_path_buf(),
            message: "unknown image format: use a .png or .exr extension".into(),
        }),
    }
}

/// Encodes `img` as an 8-bit sRGB PNG.
///
/// # Errors
/// An empty or inconsistent image.
pub fn encode_png(img: &LinearImage) -> Result<Vec<u8>, String> {
    img.check()?;
    let bytes: Vec<u8> = img.pixels.iter().flat_map(|p| p.to_srgb8()).collect();
    let mut out = Vec::new();
    image::write_buffer_with_format(
        &mut Cursor::new(&mut out),
        &bytes,
        img.width,
        img.height,
        image::ExtendedColorType::Rgb8,
        image::ImageFormat::Png,
    )
    .map_err(|e| e.to_string())?;
    Ok(out)
}

/// Encodes `img` as a 32-bit float linear RGB OpenEXR file (ZIP-compressed by the `exr`
/// crate's defaults).
///
/// # Errors
/// An empty or inconsistent image.
pub fn encode_exr(img: &LinearImage) -> Result<Vec<u8>, String> {
    use exr::prelude::*;
    img.check()?;
    let w = img.width as usize;
    let channels = SpecificChannels::rgb(|Vec2(x, y): Vec2<usize>| {
        let p = img.pixels[y * w + x];
        (p.r, p.g, p.b)
    });
    let image = Image::from_channels((w, img.height as usize), channels);
    let mut out = Cursor::new(Vec::new());
    // One block after another: parallel compression writes blocks in the order they finish,
    // so the same image would give different files.
    image
        .write()
        .non_parallel()
        .to_buffered(&mut out)
        .map_err(|e| e.to_string())?;
    Ok(out.into_inner())
}

/// Writes `img` atomically as an 8-bit sRGB PNG.
///
/// # Errors
/// [`WriteError`] naming the path.
pub fn write_png(path: &Path, img: &LinearImage) -> Result<(), WriteError> {
    let bytes = encode_png(img).map_err(|message| WriteError::Encode {
        path: path.into(),
        message,
    })?;
    write_atomic(path, |w| w.write_all(&bytes))
}

/// Writes `img` atomically as a 32-bit float linear EXR.
///
/// # Errors
/// [`WriteError`] naming the path.
pub fn write_exr(path: &Path, img: &LinearImage) -> Result<(), WriteError> {
    let bytes = encode_exr(img).map_err(|message| WriteError::Encode {
        path: path.into(),
        message,
    })?;
    write_atomic(path, |w| w.write_all(&bytes))
}

/// Reads a PNG or EXR file (by extension) into linear RGB. PNG values are sRGB-decoded (any
/// bit depth and colour type the `image` crate reads; alpha is dropped); EXR's first RGB(A)
/// layer is read as is.
///
/// # Errors
/// [`ImageReadError`] naming the path.
pub fn read_image(path: &Path) -> Result<LinearImage, ImageReadError> {
    let format = ImageFormat::from_path(path)
        .ok_or_else(|| ImageReadError::UnknownFormat { path: path.into() })?;
    let bytes = std::fs::read(path).map_err(|source| ImageReadError::Io {
        path: path.into(),
        source,
    })?;
    let decoded = match format {
        ImageFormat::Png => decode_png(&bytes),
        ImageFormat::Exr => decode_exr(&bytes),
    };
    decoded.map_err(|message| ImageReadError::Decode {
        path: path.into(),
        message,
    })
}

/// Decodes PNG bytes into linear RGB.
///
/// # Errors
/// The decoder's message.
pub fn decode_png(bytes: &[u8]) -> Result<LinearImage, String> {
    let img = image::load_from_memory_with_format(bytes, image::ImageFormat::Png)
        .map_err(|e| e.to_string())?;
    let (width, height) = (img.width(), img.height());
    let pixels = if img.color().bytes_per_pixel() / img.color().channel_count() > 1 {
        // 16-bit: decode from 16-bit values for full precision.
        img.to_rgb16()
            .pixels()
            .map(|p| {
                let f = |v: u16| luxel_math::srgb_decode(f32::from(v) / 65535.0);
                Rgb::new(f(p[0]), f(p[1]), f(p[2]))
            })
            .collect()
    } else {
        img.to_rgb8()
            .pixels()
            .map(|p| Rgb::from_srgb8([p[0], p[1], p[2]]))
            .collect()
    };
    Ok(LinearImage {
        width,
        height,
        pixels,
    })
}

/// Decodes EXR bytes (first layer with RGB channels) into linear RGB.
///
/// # Errors
/// The decoder's message.
pub fn decode_exr(bytes: &[u8]) -> Result<LinearImage, String> {
    use exr::prelude::*;
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .rgba_channels(
            |res: Vec2<usize>, _: &RgbaChannels| (res.0, vec![Rgb::BLACK; res.0 * res.1]),
            |(w, px): &mut (usize, Vec<Rgb>),
             pos: Vec2<usize>,
             (r, g, b, _a): (f32, f32, f32, f32)| {
                px[pos.1 * *w + pos.0] = Rgb::new(r, g, b);
            },
        )
        .first_valid_layer()
        .all_attributes()
        .from_buffered(Cursor::new(bytes))
        .map_err(|e| e.to_string())?;
    let size = image.layer_data.size;
    let (_, pixels) = image.layer_data.channel_data.pixels;
    let width = u32::try_from(size.0).map_err(|_| "image too wide".to_string())?;
    let height = u32::try_from(size.1).map_err(|_| "image too tall".to_string())?;
    Ok(LinearImage {
        width,
        height,
        pixels,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_same_image_gives_the_same_exr_bytes() {
        let mut img = LinearImage::new(300, 200, Rgb::BLACK);
        for (i, p) in img.pixels.iter_mut().enumerate() {
            *p = Rgb::new(i as f32 * 1e-3, (i % 7) as f32, 0.5);
        }
        let a = encode_exr(&img).unwrap();
        for _ in 0..5 {
            assert_eq!(encode_exr(&img).unwrap(), a);
        }
    }

    #[test]
    fn relative_mse_is_the_mean_of_squared_error_over_reference_squared_plus_a_hundredth() {
        let a = LinearImage::new(2, 1, Rgb::splat(1.0));
        let zero = LinearImage::new(2, 1, Rgb::BLACK);
        assert_eq!(relative_mse(&a, &a), Some(0.0));
        // (1 - 0)² / (0 + 0.01) = 100 in every channel.
        assert!((relative_mse(&a, &zero).unwrap() - 100.0).abs() < 1e-9);
        // (0 - 1)² / (1 + 0.01) against a reference of 1.
        assert!((relative_mse(&zero, &a).unwrap() - 1.0 / 1.01).abs() < 1e-9);
        let mut half = zero.clone();
        half.pixels[0] = Rgb::splat(1.0);
        assert!((relative_mse(&half, &zero).unwrap() - 50.0).abs() < 1e-9);
        assert_eq!(relative_mse(&a, &LinearImage::new(1, 2, Rgb::BLACK)), None);
    }

    fn gradient(w: u32, h: u32) -> LinearImage {
        let mut img = LinearImage::new(w, h, Rgb::BLACK);
        for y in 0..h {
            for x in 0..w {
                img.pixels[(y * w + x) as usize] =
                    Rgb::new(x as f32 / (w - 1) as f32, y as f32 / (h - 1) as f32, 0.25);
            }
        }
        img
    }

    #[test]
    fn exr_round_trips_exactly_including_hdr_values() {
        let mut img = gradient(17, 9);
        img.pixels[3] = Rgb::new(12.5, 1e-4, 1000.0);
        let back = decode_exr(&encode_exr(&img).unwrap()).unwrap();
        assert_eq!(back, img);
    }

    #[test]
    fn png_round_trips_within_8_bit_srgb_quantisation() {
        let img = gradient(16, 8);
        let back = decode_png(&encode_png(&img).unwrap()).unwrap();
        assert_eq!((back.width, back.height), (16, 8));
        for (a, b) in img.pixels.iter().zip(&back.pixels) {
            // Every value survives encode -> 8 bit -> decode to the nearest 8-bit code.
            assert_eq!(a.to_srgb8(), b.to_srgb8());
        }
        // Top-left is (0, 0): black-red ramp starts at 0.
        assert_eq!(back.get(0, 0).to_srgb8(), [0, 0, 137]);
        assert_eq!(back.get(15, 7).to_srgb8(), [255, 255, 137]);
    }

    #[test]
    fn files_are_written_atomically_and_read_back() {
        let d = tempfile::tempdir().unwrap();
        let img = gradient(5, 4);
        for name in ["a.png", "b.exr", "C.PNG"] {
            let p = d.path().join(name);
            write_image(&p, &img).unwrap();
            let back = read_image(&p).unwrap();
            assert_eq!((back.width, back.height), (5, 4));
        }
        assert!(write_image(&d.path().join("x.bmp"), &img).is_err());
        let empty = LinearImage {
            width: 0,
            height: 3,
            pixels: vec![],
        };
        let e = write_image(&d.path().join("e.png"), &empty).unwrap_err();
        assert!(e.to_string().contains("0x3"), "{e}");
        std::fs::write(d.path().join("bad.png"), b"not a png").unwrap();
        assert!(matches!(
            read_image(&d.path().join("bad.png")),
            Err(ImageReadError::Decode { .. })
        ));
        let mut names: Vec<_> = std::fs::read_dir(d.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        names.sort();
        assert_eq!(names, ["C.PNG", "a.png", "b.exr", "bad.png"]);
    }
}
