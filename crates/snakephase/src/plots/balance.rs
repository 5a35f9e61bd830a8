//! The curves of harmonic balance (§4.2, eq 20) against an input parameter
//! (Fig 14 and `snakephase balance`'s figure): one polyline per run of
//! equal stability, stable solid, unstable or spurious dashed.

use crate::figure::{Layer, Polyline, Rgba};

/// A point of a balance curve: the parameter, the drawn value (a lag or a
/// magnitude, rad) and the stability of the periodic orbit the solution
/// seeds (`None`: shooting found no orbit near it, a spurious root).
pub type BranchPoint = (f64, f64, Option<bool>);

/// The polylines of a balance curve: each run of equal stability one line,
/// joined to the next run's first point so that the curve stays
/// connected; stable runs solid, unstable or spurious runs dashed, each
/// style labelled once.
#[must_use]
pub fn branch_layers(c: &[BranchPoint]) -> Vec<Layer> {
    let mut layers = Vec::new();
    let (mut labelled_s, mut labelled_u) = (false, false);
    let mut k = 0;
    while k < c.len() {
        let st = c[k].2;
        let mut e = k;
        while e + 1 < c.len() && c[e + 1].2 == st {
            e += 1;
        }
        let end = (e + 1).min(c.len() - 1);
        let pts: Vec<[f64; 2]> = c[k..=end].iter().map(|p| [p.0, p.1]).collect();
        let line = match st {
            Some(true) => {
                let l = Polyline::new(pts).color(Rgba::PALETTE[0]).width(2.2);
                if labelled_s {
                    l
                } else {
                    labelled_s = true;
                    l.label("balance, stable orbit")
                }
            }
            _ => {
                let l = Polyline::new(pts)
                    .color(Rgba::PALETTE[1])
                    .width(1.8)
                    .dash(6.0, 4.0);
                if labelled_u {
                    l
                } else {
                    labelled_u = true;
                    l.label("balance, unstable or spurious")
                }
            }
        };
        layers.push(Layer::Polyline(line));
        k = e + 1;
    }
    layers
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dashed(l: &Layer) -> bool {
        matches!(l, Layer::Polyline(p) if p.dash.is_some())
    }

    #[test]
    fn runs_of_equal_stability_are_one_line_each_joined_and_labelled_once() {
        let c = [
            (0.0, 0.1, Some(true)),
            (1.0, 0.2, Some(true)),
            (2.0, 0.3, Some(false)),
            (3.0, 0.4, None),
            (4.0, 0.5, Some(true)),
        ];
        let layers = branch_layers(&c);
        // Unstable and spurious are two runs of one style.
        let styles: Vec<bool> = layers.iter().map(dashed).collect();
        assert_eq!(styles, [false, true, true, false]);
        let Layer::Polyline(first) = &layers[0] else {
            panic!("a polyline")
        };
        // Joined to the unstable run's first point.
        assert_eq!(first.points.last(), Some(&[2.0, 0.3]));
        let labels: Vec<_> = layers
            .iter()
            .filter_map(|l| match l {
                Layer::Polyline(p) => p.label.clone(),
                _ => None,
            })
            .collect();
        assert_eq!(
            labels,
            ["balance, stable orbit", "balance, unstable or spurious"]
        );
        assert!(branch_layers(&[]).is_empty());
    }
}
