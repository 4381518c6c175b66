//! An RGB picture and the few shapes the renderer needs: rectangles, filled discs and
//! polygons, thick line segments; saved as PNG. Coordinates are pixels, x right and y down; anything drawn outside
//! the picture is dropped.

use std::path::Path;

/// An sRGB colour.
pub type Rgb = [u8; 3];
/// White.
pub const WHITE: Rgb = [255, 255, 255];
/// Black.
pub const BLACK: Rgb = [0, 0, 0];

/// An RGB picture, row by row from the top.
#[derive(Clone, Debug)]
pub struct Image {
    width: u32,
    height: u32,
    pixels: Vec<Rgb>,
}

impl Image {
    /// A `width` × `height` picture filled with `background`.
    pub fn new(width: u32, height: u32, background: Rgb) -> Image {
        Image {
            width,
            height,
            pixels: vec![background; width as usize * height as usize],
        }
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The colour at (`x`, `y`), or `None` outside.
    pub fn pixel(&self, x: i64, y: i64) -> Option<Rgb> {
        self.index(x, y).map(|k| self.pixels[k])
    }

    fn index(&self, x: i64, y: i64) -> Option<usize> {
        let inside = (0..self.width as i64).contains(&x) && (0..self.height as i64).contains(&y);
        inside.then(|| y as usize * self.width as usize + x as usize)
    }

    fn set(&mut self, x: i64, y: i64, colour: Rgb) {
        if let Some(k) = self.index(x, y) {
            self.pixels[k] = colour;
        }
    }

    /// Mixes `colour` into the pixel at (`x`, `y`) with weight `alpha` (0 to 1).
    pub fn blend(&mut self, x: i64, y: i64, colour: Rgb, alpha: f64) {
        if let Some(k) = self.index(x, y) {
            let a = alpha.clamp(0.0, 1.0);
            let old = self.pixels[k];
            self.pixels[k] = std::array::from_fn(|c| {
                (a * colour[c] as f64 + (1.0 - a) * old[c] as f64).round() as u8
            });
        }
    }

    /// Fills the pixels with `x0 <= x < x1` and `y0 <= y < y1`.
    pub fn fill_rect(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, colour: Rgb) {
        let (x0, x1) = (x0.max(0), x1.min(self.width as i64));
        let (y0, y1) = (y0.max(0), y1.min(self.height as i64));
        for y in y0..y1 {
            for x in x0..x1 {
                self.set(x, y, colour);
            }
        }
    }

    /// Fills the disc of radius `r` around (`cx`, `cy`): the pixels whose centres lie in it,
    /// and always the pixel under the centre, so a tiny disc still shows.
    pub fn disc(&mut self, cx: f64, cy: f64, r: f64, colour: Rgb) {
        self.set(cx.floor() as i64, cy.floor() as i64, colour);
        let (y0, y1) = ((cy - r).floor() as i64, (cy + r).ceil() as i64);
        let (x0, x1) = ((cx - r).floor() as i64, (cx + r).ceil() as i64);
        for y in y0..=y1 {
            let dy = y as f64 + 0.5 - cy;
            for x in x0..=x1 {
                let dx = x as f64 + 0.5 - cx;
                if dx * dx + dy * dy <= r * r {
                    self.set(x, y, colour);
                }
            }
        }
    }

    /// A segment from `a` to `b`, `2 r` pixels thick with round ends.
    pub fn line(&mut self, a: (f64, f64), b: (f64, f64), r: f64, colour: Rgb) {
        let length = (b.0 - a.0).hypot(b.1 - a.1);
        // Discs every half pixel leave no gaps whatever the slope.
        let steps = (2.0 * length).ceil().max(1.0) as usize;
        for k in 0..=steps {
            let f = k as f64 / steps as f64;
            self.disc(a.0 + f * (b.0 - a.0), a.1 + f * (b.1 - a.1), r, colour);
        }
    }

    /// Fills the closed polygon `points` by the even-odd rule: the pixels whose centres lie
    /// inside it.
    pub fn fill_polygon(&mut self, points: &[(f64, f64)], colour: Rgb) {
        if points.len() < 3 {
            return;
        }
        let (top, bottom) = points
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.1), b.max(p.1))
            });
        let last = ((bottom - 0.5).floor() as i64).min(self.height as i64 - 1);
        let mut crossings = Vec::new();
        for y in (top - 0.5).ceil().max(0.0) as i64..=last {
            let cy = y as f64 + 0.5;
            crossings.clear();
            for (k, &a) in points.iter().enumerate() {
                let b = points[(k + 1) % points.len()];
                if (a.1 <= cy) != (b.1 <= cy) {
                    crossings.push(a.0 + (cy - a.1) / (b.1 - a.1) * (b.0 - a.0));
                }
            }
            crossings.sort_by(f64::total_cmp);
            for span in crossings.chunks_exact(2) {
                let x0 = ((span[0] - 0.5).ceil() as i64).max(0);
                let x1 = ((span[1] - 0.5).floor() as i64).min(self.width as i64 - 1);
                for x in x0..=x1 {
                    self.set(x, y, colour);
                }
            }
        }
    }

    /// The outline of the rectangle `x0 <= x < x1`, `y0 <= y < y1`, `t` pixels thick, inside it.
    pub fn frame(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, t: i64, colour: Rgb) {
        self.fill_rect(x0, y0, x1, y0 + t, colour);
        self.fill_rect(x0, y1 - t, x1, y1, colour);
        self.fill_rect(x0, y0, x0 + t, y1, colour);
        self.fill_rect(x1 - t, y0, x1, y1, colour);
    }

    /// Writes the picture as an 8-bit RGB PNG.
    pub fn write_png(&self, path: &Path) -> Result<(), png::EncodingError> {
        let file = std::io::BufWriter::new(std::fs::File::create(path)?);
        let mut encoder = png::Encoder::new(file, self.width, self.height);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header()?;
        writer.write_image_data(self.pixels.as_flattened())?;
        writer.finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shapes_stay_inside_the_picture() {
        let mut image = Image::new(10, 6, WHITE);
        image.disc(0.5, 0.5, 3.0, BLACK);
        image.line((-5.0, 3.0), (20.0, 3.0), 0.5, BLACK);
        image.frame(0, 0, 10, 6, 1, BLACK);
        assert_eq!(image.pixel(9, 5), Some(BLACK));
        assert_eq!(image.pixel(5, 1), Some(WHITE));
        assert_eq!(image.pixel(5, 3), Some(BLACK));
        assert_eq!(image.pixel(10, 0), None);
    }

    #[test]
    fn a_tiny_disc_still_marks_its_pixel() {
        let mut image = Image::new(4, 4, WHITE);
        image.disc(2.2, 1.7, 0.1, BLACK);
        assert_eq!(image.pixel(2, 1), Some(BLACK));
    }

    #[test]
    fn a_filled_polygon_covers_the_pixels_whose_centres_it_holds() {
        let black = |image: &Image| image.pixels.iter().filter(|&&p| p == BLACK).count();
        // An L of 300 px², concave, and a triangle of 200 px², partly outside the picture.
        let mut image = Image::new(40, 40, WHITE);
        let l = [
            (10.0, 10.0),
            (30.0, 10.0),
            (30.0, 20.0),
            (20.0, 20.0),
            (20.0, 30.0),
            (10.0, 30.0),
        ];
        image.fill_polygon(&l, BLACK);
        assert_eq!(black(&image), 300);
        assert_eq!(image.pixel(25, 25), Some(WHITE));
        assert_eq!(image.pixel(25, 15), Some(BLACK));
        let mut image = Image::new(40, 40, WHITE);
        image.fill_polygon(&[(-10.0, 0.0), (30.0, 0.0), (-10.0, 20.0)], BLACK);
        let inside = black(&image);
        // Of its 400 px², the part at x ≥ 0: the triangle (0, 0), (30, 0), (0, 15), 225 px².
        assert!((inside as i64 - 225).abs() <= 20, "{inside}");
    }
}
