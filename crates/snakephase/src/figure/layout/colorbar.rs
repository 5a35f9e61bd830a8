//! The colorbar right of a panel: the first heat map's colormap over its
//! value range, nice ticks, and lines at the first contour layer's levels.

use super::{frame_rects, text_width, Item, Metrics, Rect};
use crate::figure::text::cap_height;
use crate::figure::ticks::{self, Tick};
use crate::figure::{Anchor, Colorbar, Heatmap, Layer, Panel, Rgba};

/// A panel's colorbar with what it describes.
pub(super) struct Spec<'a> {
    bar: &'a Colorbar,
    heat: &'a Heatmap,
    range: (f64, f64),
    ticks: Vec<Tick>,
}

impl<'a> Spec<'a> {
    /// The colorbar of `p` when it has one and a heat map to describe,
    /// with about `target` (at least 5) ticks.
    pub(super) fn of(p: &'a Panel, target: usize) -> Option<Self> {
        let heat = p.layers.iter().find_map(|l| match l {
            Layer::Heatmap(h) => Some(h),
            _ => None,
        })?;
        let bar = p.colorbar.as_ref()?;
        let range = heat.resolved_range();
        let ticks = ticks::nice(range.0, range.1, target.max(5));
        Some(Self {
            bar,
            heat,
            range,
            ticks,
        })
    }

    /// The right margin of a panel with this colorbar.
    pub(super) fn margin(&self, m: &Metrics) -> f32 {
        let lw = self
            .ticks
            .iter()
            .map(|t| text_width(&t.1, m.tick_font))
            .fold(0.0, f32::max);
        let label = if self.bar.label.is_empty() {
            0.0
        } else {
            m.label_font * 1.6
        };
        m.pad + m.bar_gap + m.bar_w + m.tick_len + m.y_label_gap + lw + label
    }

    /// The bar, contour-level lines, frame, ticks, tick labels and label.
    pub(super) fn items(&self, p: &Panel, plot: Rect, m: &Metrics, items: &mut Vec<Item>) {
        let f = m.frame;
        let dark = Rgba::DARK;
        let (lo, hi) = self.range;
        let bar = Rect {
            x0: plot.x1 + m.bar_gap,
            y0: plot.y0,
            x1: (plot.x1 + m.bar_gap + m.bar_w).round(),
            y1: plot.y1,
        };
        items.push(Item::Colorbar {
            rect: bar,
            colormap: self.heat.colormap,
        });
        let vy = |v: f64| bar.y1 - (((v - lo) / (hi - lo)) as f32) * bar.h();
        // Contour levels of the first contour layer, as lines across the bar.
        if let Some(c) = p.layers.iter().find_map(|l| match l {
            Layer::Contours(c) => Some(c),
            _ => None,
        }) {
            for lv in c.resolved_levels() {
                if lv > lo && lv < hi {
                    let y = vy(lv);
                    items.push(Item::Rect {
                        rect: Rect {
                            x0: bar.x0,
                            y0: y - 0.5 * f,
                            x1: bar.x1,
                            y1: y + 0.5 * f,
                        },
                        color: c.color,
                        clip: None,
                    });
                }
            }
        }
        for r in frame_rects(bar, f) {
            items.push(Item::Rect {
                rect: r,
                color: dark,
                clip: None,
            });
        }
        let mut lw = 0.0f32;
        for (v, label) in &self.ticks {
            let y = vy(*v);
            items.push(Item::Rect {
                rect: Rect {
                    x0: bar.x1 + f,
                    y0: y - 0.5 * f,
                    x1: bar.x1 + f + m.tick_len,
                    y1: y + 0.5 * f,
                },
                color: dark,
                clip: None,
            });
            items.push(Item::Text {
                pos: [
                    bar.x1 + f + m.tick_len + m.tick_label_gap,
                    y + 0.5 * cap_height(m.tick_font),
                ],
                text: label.clone(),
                size: m.tick_font,
                color: dark,
                anchor: Anchor::Left,
                rotated: false,
            });
            lw = lw.max(text_width(label, m.tick_font));
        }
        if !self.bar.label.is_empty() {
            items.push(Item::Text {
                pos: [
                    bar.x1 + f + m.tick_len + m.tick_label_gap + lw + m.label_font * 1.1,
                    0.5 * (bar.y0 + bar.y1),
                ],
                text: self.bar.label.clone(),
                size: m.label_font,
                color: dark,
                anchor: Anchor::Center,
                rotated: true,
            });
        }
    }
}
