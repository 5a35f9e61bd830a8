//! Panels and figures: a [`Figure`] is a grid of [`Panel`]s, each with two
//! [`PlotAxis`]es and a stack of [`Layer`]s.

use super::{Aspect, Colorbar, Layer, Legend, PlotAxis, Rgba};

/// One panel: axes, layers, optional legend and colorbar, in a grid cell.
#[derive(Clone, Debug, PartialEq)]
pub struct Panel {
    /// Title above the plot (markup).
    pub title: Option<String>,
    /// Horizontal axis.
    pub x: PlotAxis,
    /// Vertical axis.
    pub y: PlotAxis,
    /// Aspect.
    pub aspect: Aspect,
    /// Layers, back to front.
    pub layers: Vec<Layer>,
    /// Legend of labelled polylines and markers.
    pub legend: Option<Legend>,
    /// Colorbar.
    pub colorbar: Option<Colorbar>,
    /// Grid cell (row, column), 0-based from the top left.
    pub cell: (usize, usize),
    /// Rows and columns spanned.
    pub span: (usize, usize),
}

impl Panel {
    /// An empty panel in cell (0, 0).
    #[must_use]
    pub fn new(x: PlotAxis, y: PlotAxis) -> Self {
        Self {
            title: None,
            x,
            y,
            aspect: Aspect::Auto,
            layers: Vec::new(),
            legend: None,
            colorbar: None,
            cell: (0, 0),
            span: (1, 1),
        }
    }
    /// Sets the title.
    #[must_use]
    pub fn title(mut self, t: impl Into<String>) -> Self {
        self.title = Some(t.into());
        self
    }
    /// Equal aspect.
    #[must_use]
    pub fn equal_aspect(mut self) -> Self {
        self.aspect = Aspect::Equal;
        self
    }
    /// Adds a layer on top.
    #[must_use]
    pub fn layer(mut self, l: Layer) -> Self {
        self.layers.push(l);
        self
    }
    /// Adds layers on top.
    #[must_use]
    pub fn layers(mut self, l: impl IntoIterator<Item = Layer>) -> Self {
        self.layers.extend(l);
        self
    }
    /// A legend.
    #[must_use]
    pub fn legend(mut self, l: Legend) -> Self {
        self.legend = Some(l);
        self
    }
    /// A colorbar.
    #[must_use]
    pub fn colorbar(mut self, c: Colorbar) -> Self {
        self.colorbar = Some(c);
        self
    }
    /// Places the panel in grid cell (row, col).
    #[must_use]
    pub fn at(mut self, row: usize, col: usize) -> Self {
        self.cell = (row, col);
        self
    }
    /// Spans `rows × cols` cells.
    #[must_use]
    pub fn span(mut self, rows: usize, cols: usize) -> Self {
        self.span = (rows.max(1), cols.max(1));
        self
    }
}

/// A whole figure.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    /// Width, logical px.
    pub width: u32,
    /// Height, logical px.
    pub height: u32,
    /// Device pixels per logical pixel (2 for high-DPI).
    pub scale: f32,
    /// Background.
    pub background: Rgba,
    /// Title over all panels (markup).
    pub title: Option<String>,
    /// Grid rows and columns.
    pub grid: (usize, usize),
    /// Panels.
    pub panels: Vec<Panel>,
    /// Base font size: the em of tick labels and legend entries, logical px
    /// (axis labels and titles are larger). The default is 10 pt at 100
    /// logical px per inch ([`crate::figure::text::DEFAULT_FONT_EM`]).
    pub font_size: f32,
    /// Extra PNG text chunks / SVG metadata (key, value): the command line
    /// or configuration that made the figure.
    pub metadata: Vec<(String, String)>,
}

impl Figure {
    /// An empty white figure of `width × height` logical px, one cell.
    #[must_use]
    pub fn new(width: u32, height: u32) -> Self {
        Self {
            width,
            height,
            scale: 1.0,
            background: Rgba::WHITE,
            title: None,
            grid: (1, 1),
            panels: Vec::new(),
            font_size: crate::figure::text::DEFAULT_FONT_EM,
            metadata: Vec::new(),
        }
    }
    /// A grid of `rows × cols` cells.
    #[must_use]
    pub fn grid(mut self, rows: usize, cols: usize) -> Self {
        self.grid = (rows.max(1), cols.max(1));
        self
    }
    /// Adds a panel.
    #[must_use]
    pub fn panel(mut self, p: Panel) -> Self {
        self.panels.push(p);
        self
    }
    /// Sets the title.
    #[must_use]
    pub fn title(mut self, t: impl Into<String>) -> Self {
        self.title = Some(t.into());
        self
    }
    /// Sets the scale.
    #[must_use]
    pub fn scale(mut self, s: f32) -> Self {
        self.scale = s;
        self
    }
    /// Adds a metadata entry.
    #[must_use]
    pub fn meta(mut self, key: impl Into<String>, value: impl Into<String>) -> Self {
        self.metadata.push((key.into(), value.into()));
        self
    }
    /// The print resolution, device px per inch: a logical px is 1/100 in
    /// ([`crate::figure::text::LOGICAL_DPI`]), so 100 × the scale.
    #[must_use]
    pub fn dpi(&self) -> f32 {
        self.scale * crate::figure::text::LOGICAL_DPI
    }
    /// The figure laid out at `width_in × height_in` inches and rendered at
    /// `dpi` device px per inch (fonts stay 10 pt: text keeps its printed
    /// size and the panels get the room). `None` keeps that part as it is.
    #[must_use]
    pub fn sized(
        mut self,
        width_in: Option<f32>,
        height_in: Option<f32>,
        dpi: Option<f32>,
    ) -> Self {
        let logical =
            |inches: f32| (inches * crate::figure::text::LOGICAL_DPI).round().max(1.0) as u32;
        if let Some(w) = width_in.filter(|w| w.is_finite() && *w > 0.0) {
            self.width = logical(w);
        }
        if let Some(h) = height_in.filter(|h| h.is_finite() && *h > 0.0) {
            self.height = logical(h);
        }
        if let Some(d) = dpi.filter(|d| d.is_finite() && *d > 0.0) {
            self.scale = d / crate::figure::text::LOGICAL_DPI;
        }
        self
    }
    /// Output size in device pixels.
    #[must_use]
    pub fn pixel_size(&self) -> (u32, u32) {
        (
            ((self.width as f32) * self.scale).round().max(1.0) as u32,
            ((self.height as f32) * self.scale).round().max(1.0) as u32,
        )
    }
}
