//! Axes and panel furniture: [`PlotAxis`] with its [`Ticks`], the
//! [`Legend`] position, the [`Colorbar`] and the panel [`Aspect`].

/// Tick placement of an axis.
#[derive(Clone, Debug, PartialEq)]
pub enum Ticks {
    /// "Nice" numbers (1, 2, 2.5, 5 × 10^k), about 5–8 ticks.
    Auto,
    /// Multiples of π/2 (or π/4 on short ranges), labelled −π, −π/2, 0, π/2, π.
    Pi,
    /// Whole numbers only (counts: links, cycles, iterations), nice steps
    /// of at least 1.
    Integer,
    /// A log scale: the data are log₁₀ values, ticks at decades (and 2, 5
    /// × 10^k on short ranges) labelled with the values themselves.
    Log10,
    /// Given positions and labels.
    Given(Vec<(f64, String)>),
    /// No ticks.
    None,
}

/// One axis of a panel (named apart from the shape-space grid axis
/// `field::Axis`).
#[derive(Clone, Debug, PartialEq)]
pub struct PlotAxis {
    /// Label (markup).
    pub label: String,
    /// The range; `None` fits the data (heat maps exactly, others with 4% padding).
    pub range: Option<(f64, f64)>,
    /// Ticks.
    pub ticks: Ticks,
    /// Grid lines at the ticks.
    pub grid: bool,
}

impl PlotAxis {
    /// An axis with automatic range and nice ticks.
    #[must_use]
    pub fn new(label: impl Into<String>) -> Self {
        Self {
            label: label.into(),
            range: None,
            ticks: Ticks::Auto,
            grid: false,
        }
    }
    /// Fixes the range.
    #[must_use]
    pub fn range(mut self, lo: f64, hi: f64) -> Self {
        self.range = Some((lo, hi));
        self
    }
    /// Ticks at multiples of π/2.
    #[must_use]
    pub fn pi_ticks(mut self) -> Self {
        self.ticks = Ticks::Pi;
        self
    }
    /// Ticks at whole numbers only (count axes).
    #[must_use]
    pub fn integer_ticks(mut self) -> Self {
        self.ticks = Ticks::Integer;
        self
    }
    /// A log scale: the axis's data are log₁₀ of the values shown.
    #[must_use]
    pub fn log10(mut self) -> Self {
        self.ticks = Ticks::Log10;
        self
    }
    /// Grid lines.
    #[must_use]
    pub fn grid(mut self) -> Self {
        self.grid = true;
        self
    }
}

/// Where a legend sits: inside the plot area, or right of it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Legend {
    /// Top right.
    UpperRight,
    /// Top left.
    UpperLeft,
    /// Bottom right.
    LowerRight,
    /// Bottom left.
    LowerLeft,
    /// Outside the plot, right of it at its top (the panel's right margin
    /// grows to hold it): for panels whose data fill every corner. Not
    /// for a panel with a colour bar, which takes that place.
    OutsideRight,
}

/// A colorbar right of the panel for the panel's first heat map, with nice
/// ticks and lines at the contour levels of the panel's first contour layer.
#[derive(Clone, Debug, PartialEq)]
pub struct Colorbar {
    /// Label beside the bar (markup).
    pub label: String,
}

impl Colorbar {
    /// A labelled colorbar.
    #[must_use]
    pub fn new(label: impl Into<String>) -> Self {
        Self {
            label: label.into(),
        }
    }
}

/// How the plot area's shape is chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Aspect {
    /// Fill the cell.
    Auto,
    /// One data unit is as long on x as on y (shape spaces, workspaces).
    Equal,
}
