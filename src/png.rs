//! SVG to PNG in-process, so that a figure needs no external converter.
//!
//! Parsing and rasterising are resvg's (`usvg` + `tiny-skia`, the renderer
//! the Rust ecosystem trusts for SVG). Text is drawn with the system's
//! fonts, found as fontconfig and the usual font folders list them; the
//! plots ask for `sans-serif`. A machine without any font still gets its
//! PNG, with the lines and no text: [`Png::fonts`] says so, and the caller
//! tells the user (the SVG beside it is complete).

use std::sync::Arc;

use resvg::usvg;

use crate::error::{Error, Result};

/// A rasterised figure.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Png {
    /// The PNG file's bytes.
    pub bytes: Vec<u8>,
    /// Its size in pixels.
    pub width: u32,
    /// Its size in pixels.
    pub height: u32,
    /// Font faces found on this machine (0: the PNG has no text).
    pub fonts: usize,
}

/// Sans-serif families to draw text with, the first one installed wins.
const SANS_SERIF: [&str; 7] = [
    "DejaVu Sans",
    "Liberation Sans",
    "Noto Sans",
    "Arial",
    "Helvetica",
    "FreeSans",
    "Cantarell",
];

/// The system's fonts, loaded once per process.
fn fonts() -> Arc<usvg::fontdb::Database> {
    static DB: std::sync::OnceLock<Arc<usvg::fontdb::Database>> = std::sync::OnceLock::new();
    DB.get_or_init(|| {
        let mut db = usvg::fontdb::Database::new();
        db.load_system_fonts();
        // fontdb maps `sans-serif` to Arial and `serif` (the fallback) to
        // Times New Roman, which few Linux machines have: use the first
        // common sans-serif family installed, else any family at all.
        let families: Vec<String> = db
            .faces()
            .filter_map(|f| f.families.first().map(|(name, _)| name.clone()))
            .collect();
        let chosen = SANS_SERIF
            .iter()
            .find(|want| families.iter().any(|f| f == *want))
            .map(|f| f.to_string())
            .or_else(|| families.iter().min().cloned());
        if let Some(family) = chosen {
            db.set_sans_serif_family(family.clone());
            db.set_serif_family(family);
        }
        Arc::new(db)
    })
    .clone()
}

/// Rasterise `svg` at `scale` times its own size (white background).
pub fn from_svg(svg: &str, scale: f32) -> Result<Png> {
    let db = fonts();
    let faces = db.len();
    let resolver = usvg::FontdbResolver::new(move || db);
    let resolvers = usvg::Resolvers {
        font: &resolver,
        ..usvg::Resolvers::default()
    };
    let tree = usvg::Tree::from_str(svg, &usvg::Options::default(), &resolvers)
        .map_err(|e| Error::Invalid(format!("the figure's SVG does not parse: {e}")))?;
    let size = tree.size().to_int_size().scale_by(scale).ok_or_else(|| {
        Error::Invalid(format!("cannot draw the figure at {scale} times its size"))
    })?;
    let mut pixmap =
        resvg::tiny_skia::Pixmap::new(size.width(), size.height()).ok_or_else(|| {
            Error::Invalid(format!(
                "a {}x{} figure is too large to draw",
                size.width(),
                size.height()
            ))
        })?;
    pixmap.fill(resvg::tiny_skia::Color::WHITE);
    resvg::render(
        &tree,
        resvg::tiny_skia::Transform::from_scale(scale, scale),
        &mut pixmap.as_mut(),
    );
    let bytes = pixmap
        .encode_png()
        .map_err(|e| Error::Invalid(format!("cannot encode the PNG: {e}")))?;
    Ok(Png {
        bytes,
        width: size.width(),
        height: size.height(),
        fonts: faces,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_small_svg_becomes_a_png_of_its_size_times_the_scale() {
        let svg = r#"<svg xmlns="http://www.w3.org/2000/svg" width="40" height="30">
            <rect x="0" y="0" width="20" height="30" fill="rgb(0,0,255)"/></svg>"#;
        let png = from_svg(svg, 2.0).unwrap();
        assert_eq!((png.width, png.height), (80, 60));
        assert_eq!(&png.bytes[..8], b"\x89PNG\r\n\x1a\n");
        assert!(from_svg("<svg", 1.0).is_err());
    }
}
