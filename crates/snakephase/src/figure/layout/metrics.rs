//! Every size the layout uses, in device pixels, derived once per figure
//! from its base font size and scale.

/// Layout sizes in device pixels: fonts, gaps, margins, tick, colorbar,
/// legend, arrowhead and marker sizes. `s` is device pixels per logical
/// pixel; every field is a logical size times `s`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Metrics {
    /// Device pixels per logical pixel.
    pub s: f32,
    /// Tick labels and legend entries.
    pub tick_font: f32,
    /// Axis and colorbar labels (1.17 × the base font).
    pub label_font: f32,
    /// Panel titles (1.33 × the base font).
    pub title_font: f32,
    /// The figure title (1.5 × the base font).
    pub figure_title_font: f32,
    /// Length of a tick mark.
    pub tick_len: f32,
    /// Width of the frame, ticks and grid lines (at least one device px).
    pub frame: f32,
    /// Axis length per automatic tick (about one tick per 100 logical px).
    pub tick_spacing: f32,
    /// Padding inside each grid cell around the panel.
    pub pad: f32,
    /// Gap between a tick mark and its label.
    pub tick_label_gap: f32,
    /// Room after tick labels before what follows them: the y axis label,
    /// and the colorbar's tick labels in its margin.
    pub y_label_gap: f32,
    /// Space above the plot of a panel without a title.
    pub untitled_top: f32,
    /// Right margin of a panel without a colorbar.
    pub right_pad: f32,
    /// Gap between the plot and its colorbar.
    pub bar_gap: f32,
    /// Width of a colorbar.
    pub bar_w: f32,
    /// Length of a line sample in the legend.
    pub legend_sample: f32,
    /// Legend inset from the plot frame, and its inner horizontal padding.
    pub legend_inset: f32,
    /// Gap between a legend sample and its text.
    pub legend_text_gap: f32,
    /// Vertical padding inside the legend box (half above, half below).
    pub legend_vpad: f32,
    /// How far simplifying a contour may move its line, device px
    /// (matplotlib's `path.simplify_threshold`, 1/9 px).
    pub contour_tol: f32,
    /// Dash (on, off) of negative contour levels.
    pub contour_dash: (f32, f32),
    /// Smallest arrowhead of a polyline.
    pub path_head_min: f32,
    /// Smallest radius of a polyline's start marker.
    pub start_marker_min: f32,
    /// Width of the white ring around a start marker.
    pub start_marker_ring: f32,
    /// Quiver arrows shorter than this are skipped.
    pub quiver_min_len: f32,
    /// Largest quiver arrowhead.
    pub quiver_head_max: f32,
    /// Smallest width of a robot link bar.
    pub link_min: f32,
    /// Smallest width of a robot wheel axle.
    pub wheel_min: f32,
    /// Smallest radius of a robot joint.
    pub joint_min: f32,
    /// Width of a joint's dark edge.
    pub joint_edge: f32,
    /// Outline width of filled shapes.
    pub shape_outline: f32,
}

impl Metrics {
    /// The sizes for base font size `font_size` (logical px) at `scale`
    /// device px per logical px.
    #[must_use]
    pub fn new(font_size: f32, scale: f32) -> Self {
        let s = scale.max(0.01);
        Self {
            s,
            tick_font: font_size * s,
            label_font: font_size * 1.17 * s,
            title_font: font_size * 1.33 * s,
            figure_title_font: font_size * 1.5 * s,
            tick_len: 4.0 * s,
            frame: (1.0 * s).max(1.0),
            tick_spacing: 100.0 * s,
            pad: 6.0 * s,
            tick_label_gap: 3.0 * s,
            y_label_gap: 4.0 * s,
            untitled_top: 4.0 * s,
            right_pad: 10.0 * s,
            bar_gap: 12.0 * s,
            bar_w: 14.0 * s,
            legend_sample: 24.0 * s,
            legend_inset: 8.0 * s,
            legend_text_gap: 6.0 * s,
            legend_vpad: 8.0 * s,
            contour_tol: 1.0 / 9.0,
            contour_dash: (4.0 * s, 2.5 * s),
            path_head_min: 12.0 * s,
            start_marker_min: 5.0 * s,
            start_marker_ring: 1.2 * s,
            quiver_min_len: 0.5 * s,
            quiver_head_max: 7.0 * s,
            link_min: 2.0 * s,
            wheel_min: 1.5 * s,
            joint_min: 2.2 * s,
            joint_edge: 0.9 * s,
            shape_outline: 1.5 * s,
        }
    }

    /// About one tick per [`Self::tick_spacing`] of axis length, 3 to 8.
    #[must_use]
    pub(crate) fn tick_target(&self, len: f32) -> usize {
        ((len / self.tick_spacing) as usize).clamp(3, 8)
    }
}
