//! The charts' drawing backend: plotters' bitmap backend with the text
//! drawn by `text`, as the gallery draws its labels.

use plotters::backend::{BitMapBackend, DrawingBackend};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingErrorKind,
};

/// A backend whose text is shaped and drawn as the gallery's labels are
/// (`text::rasterize`: advances, kerning and each glyph's bearing), where
/// plotters' own ab_glyph text drops the bearings ("tim e per fram e");
/// everything else goes to the bitmap backend it wraps.
pub struct Shaped<'a>(pub BitMapBackend<'a>);

type Failed<'a> = DrawingErrorKind<<BitMapBackend<'a> as DrawingBackend>::ErrorType>;

impl<'a> DrawingBackend for Shaped<'a> {
    type ErrorType = <BitMapBackend<'a> as DrawingBackend>::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.0.get_size()
    }
    fn ensure_prepared(&mut self) -> std::result::Result<(), Failed<'a>> {
        self.0.ensure_prepared()
    }
    fn present(&mut self) -> std::result::Result<(), Failed<'a>> {
        self.0.present()
    }
    fn draw_pixel(
        &mut self,
        p: BackendCoord,
        c: BackendColor,
    ) -> std::result::Result<(), Failed<'a>> {
        self.0.draw_pixel(p, c)
    }
    fn draw_line<S: BackendStyle>(
        &mut self,
        a: BackendCoord,
        b: BackendCoord,
        s: &S,
    ) -> std::result::Result<(), Failed<'a>> {
        self.0.draw_line(a, b, s)
    }
    fn draw_rect<S: BackendStyle>(
        &mut self,
        a: BackendCoord,
        b: BackendCoord,
        s: &S,
        fill: bool,
    ) -> std::result::Result<(), Failed<'a>> {
        self.0.draw_rect(a, b, s, fill)
    }
    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        s: &S,
    ) -> std::result::Result<(), Failed<'a>> {
        self.0.draw_path(path, s)
    }
    fn draw_circle<S: BackendStyle>(
        &mut self,
        centre: BackendCoord,
        radius: u32,
        s: &S,
        fill: bool,
    ) -> std::result::Result<(), Failed<'a>> {
        self.0.draw_circle(centre, radius, s, fill)
    }
    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vertices: I,
        s: &S,
    ) -> std::result::Result<(), Failed<'a>> {
        self.0.fill_polygon(vertices, s)
    }
    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        size: (u32, u32),
        src: &[u8],
    ) -> std::result::Result<(), Failed<'a>> {
        self.0.blit_bitmap(pos, size, src)
    }

    fn estimate_text_size<T: BackendTextStyle>(
        &self,
        text: &str,
        style: &T,
    ) -> std::result::Result<(u32, u32), Failed<'a>> {
        let r = crate::text::rasterize(text, style.size() as f32);
        Ok((r.width, r.height))
    }

    fn draw_text<T: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &T,
        pos: BackendCoord,
    ) -> std::result::Result<(), Failed<'a>> {
        use plotters_backend::text_anchor::{HPos, VPos};
        let color = style.color();
        if color.alpha == 0.0 {
            return Ok(());
        }
        let r = crate::text::rasterize(text, style.size() as f32);
        let (w, h) = (r.width as i32, r.height as i32);
        let anchor = style.anchor();
        let dx = match anchor.h_pos {
            HPos::Left => 0,
            HPos::Center => -w / 2,
            HPos::Right => -w,
        };
        let dy = match anchor.v_pos {
            VPos::Top => 0,
            VPos::Center => -h / 2,
            VPos::Bottom => -h,
        };
        let turn = style.transform();
        let (width, height) = self.get_size();
        for y in 0..h {
            for x in 0..w {
                let c = r.coverage[(y * w + x) as usize];
                if c <= 0.0 {
                    continue;
                }
                let (tx, ty) = turn.transform(x + dx, y + dy);
                let (px, py) = (pos.0 + tx, pos.1 + ty);
                if px >= 0 && py >= 0 && px < width as i32 && py < height as i32 {
                    let ink = BackendColor {
                        alpha: color.alpha * f64::from(c),
                        rgb: color.rgb,
                    };
                    self.0.draw_pixel((px, py), ink)?;
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use plotters::prelude::*;

    /// Chart text is the gallery's: drawn through the backend, "time per
    /// frame" inks exactly the columns `text::rasterize` inks (plotters' own
    /// text drops glyph bearings and opens gaps inside words).
    #[test]
    fn chart_text_is_shaped_as_the_gallery_s() {
        crate::chart::register_font();
        let (w, h) = (240u32, 40u32);
        let mut buf = vec![255u8; (w * h * 3) as usize];
        {
            let root = Shaped(BitMapBackend::with_buffer(&mut buf, (w, h))).into_drawing_area();
            let style = ("sans-serif", 20).into_font().color(&BLACK);
            root.draw_text("time per frame", &style, (0, 0)).unwrap();
            root.present().unwrap();
        }
        let r = crate::text::rasterize("time per frame", 20.0);
        for x in 0..w {
            let chart = (0..h).any(|y| buf[((y * w + x) * 3) as usize] < 128);
            let raster =
                x < r.width && (0..r.height).any(|y| r.coverage[(y * r.width + x) as usize] > 0.5);
            assert_eq!(chart, raster, "column {x}");
        }
    }
}
