//! A plotters drawing backend over the renderer's RGB picture: plotters lays the chart out
//! and rasterises its shapes through `draw_pixel`; text comes from the renderer's bitmap
//! font, so a PNG needs no system font.

use crate::render::font::{inked_cells, text_height, text_width};
use crate::render::raster::Image;
use plotters_backend::text_anchor::{HPos, VPos};
use plotters_backend::{
    BackendColor, BackendCoord, BackendTextStyle, DrawingBackend, DrawingErrorKind,
};

/// Never raised: drawing into memory cannot fail (writing the PNG is done after).
#[derive(Debug, thiserror::Error)]
#[error("raster drawing")]
pub struct Never;

/// Plotters' view of a picture it draws into.
pub struct RasterBackend<'a> {
    /// The picture.
    pub image: &'a mut Image,
}

/// The plotters text size whose layout width matches the bitmap font at one pixel a cell:
/// plotters lays a character out as `0.7 · size / 1.24²` wide when it has no font of its
/// own (as here), the font advances 6 cells.
pub const PLOTTERS_SIZE_PER_SCALE: f64 = 6.0 * 1.24 * 1.24 / 0.7;

/// The font scale (pixels a cell) for plotters' text `size`.
fn scale_of(size: f64) -> i64 {
    ((size / PLOTTERS_SIZE_PER_SCALE).round() as i64).max(1)
}

impl DrawingBackend for RasterBackend<'_> {
    type ErrorType = Never;

    fn get_size(&self) -> (u32, u32) {
        (self.image.width(), self.image.height())
    }

    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<Never>> {
        Ok(())
    }

    fn present(&mut self) -> Result<(), DrawingErrorKind<Never>> {
        Ok(())
    }

    fn draw_pixel(
        &mut self,
        (x, y): BackendCoord,
        color: BackendColor,
    ) -> Result<(), DrawingErrorKind<Never>> {
        let (r, g, b) = color.rgb;
        self.image.blend(x as i64, y as i64, [r, g, b], color.alpha);
        Ok(())
    }

    fn estimate_text_size<S: BackendTextStyle>(
        &self,
        text: &str,
        style: &S,
    ) -> Result<(u32, u32), DrawingErrorKind<Never>> {
        let scale = scale_of(style.size());
        Ok((text_width(text, scale) as u32, text_height(scale) as u32))
    }

    fn draw_text<S: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &S,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<Never>> {
        let color = style.color();
        let scale = scale_of(style.size());
        let (width, height) = (text_width(text, scale) as i32, text_height(scale) as i32);
        // The anchor as plotters means it, before the text is turned.
        let dx = match style.anchor().h_pos {
            HPos::Left => 0,
            HPos::Center => -width / 2,
            HPos::Right => -width,
        };
        let dy = match style.anchor().v_pos {
            VPos::Top => 0,
            VPos::Center => -height / 2,
            VPos::Bottom => -height,
        };
        let turn = style.transform();
        let s = scale as i32;
        for (col, row) in inked_cells(text) {
            for i in 0..s {
                for j in 0..s {
                    let (x, y) = turn.transform(col as i32 * s + i + dx, row as i32 * s + j + dy);
                    self.draw_pixel((pos.0 + x, pos.1 + y), color)?;
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::raster::WHITE;
    use plotters::prelude::*;
    use plotters::style::text_anchor::{HPos, Pos, VPos};

    /// The inked box of a picture: (min x, min y, max x, max y).
    fn inked(image: &Image) -> (i64, i64, i64, i64) {
        let mut b = (i64::MAX, i64::MAX, i64::MIN, i64::MIN);
        for y in 0..image.height() as i64 {
            for x in 0..image.width() as i64 {
                if image.pixel(x, y) != Some(WHITE) {
                    b = (b.0.min(x), b.1.min(y), b.2.max(x), b.3.max(y));
                }
            }
        }
        b
    }

    /// Text is as wide as plotters lays it out, anchored where plotters asks, and turned
    /// text (the value axis' label) stands upright.
    #[test]
    fn text_is_laid_out_as_plotters_measures_it_and_turns() {
        let size = 2.0 * PLOTTERS_SIZE_PER_SCALE;
        let mut image = Image::new(200, 200, WHITE);
        let area = RasterBackend { image: &mut image }.into_drawing_area();
        let style = ("sans-serif", size).into_font().color(&BLACK);
        let (w, h) = area.estimate_text_size("t (s)", &style).unwrap();
        assert_eq!((w, h), (58, 14));
        let centred = style.pos(Pos::new(HPos::Center, VPos::Top));
        area.draw_text("t (s)", &centred, (100, 10)).unwrap();
        drop(area);
        let (x0, y0, x1, _) = inked(&image);
        // Centred on x = 100: the box is 71 to 128 (`)` inks only its middle columns).
        assert!(
            x0 == 71 && (120..=128).contains(&x1) && y0 >= 10,
            "{x0} {x1} {y0}"
        );
        let mut image = Image::new(200, 200, WHITE);
        let area = RasterBackend { image: &mut image }.into_drawing_area();
        let turned = style.transform(FontTransform::Rotate270);
        area.draw_text("value", &turned, (50, 150)).unwrap();
        drop(area);
        let (x0, y0, x1, y1) = inked(&image);
        assert!(y1 - y0 > 3 * (x1 - x0), "{x0} {y0} {x1} {y1}");
    }
}
