//! Rendering: the [`Figure`] trait, [`render`] to PNG and SVG, the embedded font and the
//! [`FigureError`] naming the file that could not be written.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};

/// The result of drawing code: plotters' errors as text (see [`txt`]).
pub type DrawResult<T = ()> = Result<T, String>;

/// A figure file could not be written.
#[derive(Debug, Clone, thiserror::Error)]
#[error("{}: {reason}", path.display())]
pub struct FigureError {
    /// The file (or directory) being written.
    pub path: PathBuf,
    /// What went wrong.
    pub reason: String,
}

impl FigureError {
    fn new(path: &Path, reason: impl std::fmt::Display) -> Self {
        Self {
            path: path.to_path_buf(),
            reason: reason.to_string(),
        }
    }
}

/// A drawing result with its error as text, for `?` in [`Figure::draw`].
pub fn txt<T, E: std::fmt::Display>(r: Result<T, E>) -> DrawResult<T> {
    r.map_err(|e| e.to_string())
}

/// A figure drawable on any plotters backend (PNG and SVG from the same code).
pub trait Figure {
    /// Draws the figure on `root`, which is already filled white.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult;
}

/// The outcome of registering the embedded font, kept so it happens once.
static FONT: OnceLock<Result<(), String>> = OnceLock::new();

/// Registers the embedded DejaVu Sans as `sans-serif` (once).
fn ensure_font() -> Result<(), String> {
    FONT.get_or_init(|| {
        register_font(
            "sans-serif",
            FontStyle::Normal,
            include_bytes!("../assets/DejaVuSans.ttf"),
        )
        .map_err(|_| "the embedded font assets/DejaVuSans.ttf is not a valid font".to_owned())
    })
    .clone()
}

/// Draws `figure` on a white `size_px` canvas into `<dir>/<stem>.png` and `<dir>/<stem>.svg`
/// (`dir` created if missing).
pub fn render(
    dir: &Path,
    stem: &str,
    size_px: (u32, u32),
    figure: &impl Figure,
) -> Result<(), FigureError> {
    std::fs::create_dir_all(dir).map_err(|e| FigureError::new(dir, e))?;
    let png = dir.join(format!("{stem}.png"));
    ensure_font().map_err(|e| FigureError::new(&png, e))?;
    {
        let root = BitMapBackend::new(&png, size_px).into_drawing_area();
        txt(root.fill(&WHITE))
            .and_then(|()| figure.draw(&root))
            .and_then(|()| txt(root.present()))
            .map_err(|e| FigureError::new(&png, e))?;
    }
    let svg = dir.join(format!("{stem}.svg"));
    {
        let root = SVGBackend::new(&svg, size_px).into_drawing_area();
        txt(root.fill(&WHITE))
            .and_then(|()| figure.draw(&root))
            .and_then(|()| txt(root.present()))
            .map_err(|e| FigureError::new(&svg, e))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Blank;

    impl Figure for Blank {
        fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
            crate::draw::draw_no_data(root)
        }
    }

    #[test]
    fn writes_both_files_and_names_the_file_on_failure() {
        let dir = tempfile::tempdir().unwrap();
        let nested = dir.path().join("a/b");
        render(&nested, "blank", (200, 100), &Blank).unwrap();
        for ext in ["png", "svg"] {
            let len = std::fs::metadata(nested.join(format!("blank.{ext}")))
                .unwrap()
                .len();
            assert!(len > 100, "blank.{ext} is {len} bytes");
        }
        let blocker = dir.path().join("file");
        std::fs::write(&blocker, "x").unwrap();
        let err = render(&blocker, "blank", (200, 100), &Blank).unwrap_err();
        assert_eq!(err.path, blocker);
        assert!(err.to_string().starts_with(&blocker.display().to_string()));
    }
}
