//! Placement of marker-line labels and legend entries (pure geometry in pixels, tested alone).

/// Where one label goes: its row above the plot (0 = nearest the plot) and its left edge (px).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Placed {
    /// Row, 0 = the row just above the plot.
    pub row: usize,
    /// Left edge of the label box, px.
    pub left: f64,
}

/// Horizontal clearance between a label box and a neighbouring box or leader, px.
pub(crate) const PAD: f64 = 1.5;
/// Clearance between a label box's edge and its own leader, px.
pub(crate) const OWN: f64 = 0.5;
/// Lines closer than this (px) cannot get labels of their own: the caller merges them.
pub(crate) const MIN_SEPARATION: f64 = PAD + OWN;

/// Places labels of widths `widths` for vertical lines at pixel positions `xs` (ascending) in
/// rows above the plot, within `[lo, hi]`. Each line's leader runs vertically from the plot up
/// to its label, and the label box contains the leader's x. Guarantees, for every pair i ≠ j:
///
/// * boxes in the same row do not overlap (they are at least [`PAD`] apart);
/// * a box never covers the x of a line whose label sits in a higher row, so no leader crosses
///   a label.
///
/// Row by row, each still unplaced label is put as near centred on its line as the gap between
/// its unplaced neighbours (and the boxes already in the row) allows; labels that do not fit
/// wait for the next row, where fewer neighbours remain. Preconditions for the guarantees:
/// lines at least [`MIN_SEPARATION`] apart, and every label narrower than the room between
/// `lo` and the leftmost line (then the leftmost remaining label always fits, so every row
/// places one). Otherwise a row that would stay empty places its first label anyway, clamped.
pub(crate) fn stack_labels(xs: &[f64], widths: &[f64], lo: f64, hi: f64) -> Vec<Placed> {
    let n = xs.len().min(widths.len());
    let mut out = vec![Placed { row: 0, left: lo }; n];
    let mut remaining: Vec<usize> = (0..n).collect();
    let mut row = 0;
    while !remaining.is_empty() {
        let mut deferred = Vec::new();
        let mut row_right = f64::NEG_INFINITY;
        for (k, &i) in remaining.iter().enumerate() {
            let prev = k.checked_sub(1).map(|p| xs[remaining[p]] + PAD);
            let next = remaining.get(k + 1).map(|&q| xs[q] - PAD);
            let left_bound = prev.unwrap_or(lo).max(row_right + PAD).max(lo);
            let right_bound = next.unwrap_or(hi).min(hi);
            let w = widths[i];
            // The box [left, left + w] must contain xs[i] with OWN to spare on each side.
            let left = (xs[i] - 0.5 * w)
                .min(right_bound - w)
                .max(left_bound)
                .max(xs[i] + OWN - w);
            let fits = left + w <= right_bound + 1e-9 && left <= xs[i] - OWN + 1e-9;
            if fits {
                out[i] = Placed { row, left };
                row_right = left + w;
            } else {
                deferred.push(i);
            }
        }
        if deferred.len() == remaining.len() {
            let i = deferred.remove(0);
            let left = (xs[i] - 0.5 * widths[i]).min(hi - widths[i]).max(lo);
            out[i] = Placed { row, left };
        }
        remaining = deferred;
        row += 1;
    }
    out
}

/// Number of label rows used by `placed` (0 when there are no labels).
pub(crate) fn rows_used(placed: &[Placed]) -> usize {
    placed.iter().map(|p| p.row + 1).max().unwrap_or(0)
}

/// Flows items of widths `widths` left to right into rows of width `avail`, `gap` px apart;
/// returns (row, left offset) per item. An item wider than a row gets a row of its own.
pub(crate) fn flow(widths: &[f64], avail: f64, gap: f64) -> Vec<(usize, f64)> {
    let mut out = Vec::with_capacity(widths.len());
    let (mut row, mut x) = (0usize, 0.0f64);
    for &w in widths {
        if x > 0.0 && x + w > avail {
            row += 1;
            x = 0.0;
        }
        out.push((row, x));
        x += w + gap;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn check(xs: &[f64], ws: &[f64], lo: f64, hi: f64) -> Result<(), String> {
        let p = stack_labels(xs, ws, lo, hi);
        for i in 0..xs.len() {
            let (a0, a1) = (p[i].left, p[i].left + ws[i]);
            if !(a0 < xs[i] && xs[i] < a1) {
                return Err(format!("box {i} [{a0}, {a1}] misses its line {}", xs[i]));
            }
            for j in 0..xs.len() {
                if i == j {
                    continue;
                }
                let (b0, b1) = (p[j].left, p[j].left + ws[j]);
                if p[i].row == p[j].row && a0 < b1 + PAD - 1e-6 && b0 < a1 + PAD - 1e-6 {
                    return Err(format!("boxes {i} and {j} overlap in row {}", p[i].row));
                }
                if p[j].row > p[i].row && a0 - PAD + 1e-6 < xs[j] && xs[j] < a1 + PAD - 1e-6 {
                    return Err(format!("box {i} covers the leader of {j}"));
                }
            }
        }
        Ok(())
    }

    #[test]
    fn close_pair_of_the_envelope_spectra_is_separated() {
        // 2 f_c = 70.02 Hz and f_b − 2 f_c = 71.75 Hz at 1.33 px/Hz: 2.3 px apart.
        let px = |f: f64| 88.0 + 1.33 * f;
        let xs = [px(35.0), px(70.02), px(71.75), px(106.9), px(141.9)];
        let ws = [20.0, 27.0, 53.0, 48.0, 20.0];
        check(&xs, &ws, 0.0, 900.0).unwrap();
        let p = stack_labels(&xs, &ws, 0.0, 900.0);
        assert_ne!(p[1].row, p[2].row, "{p:?}");
        assert_eq!(p[0].row, 0);
        // Far-apart labels sit centred on their lines.
        let lone = stack_labels(&[100.0, 500.0], &[40.0, 40.0], 0.0, 900.0);
        assert_eq!(lone[0], Placed { row: 0, left: 80.0 });
        assert_eq!(
            lone[1],
            Placed {
                row: 0,
                left: 480.0
            }
        );
    }

    #[test]
    fn many_coincident_lines_still_get_separate_rows() {
        let xs: Vec<f64> = (0..6).map(|i| 400.0 + i as f64 * MIN_SEPARATION).collect();
        let ws = vec![60.0; 6];
        check(&xs, &ws, 0.0, 900.0).unwrap();
        assert!(rows_used(&stack_labels(&xs, &ws, 0.0, 900.0)) >= 3);
    }

    proptest! {
        #[test]
        fn labels_never_overlap_nor_cross_leaders(
            mut xs in proptest::collection::vec(120.0f64..850.0, 1..16),
            ws in proptest::collection::vec(8.0f64..120.0, 16),
        ) {
            xs.sort_by(|a, b| a.total_cmp(b));
            xs.dedup_by(|a, b| (*a - *b).abs() < MIN_SEPARATION);
            let ws = &ws[..xs.len()];
            prop_assert!(check(&xs, ws, 0.0, 900.0).is_ok(), "{:?}", check(&xs, ws, 0.0, 900.0));
        }
    }

    #[test]
    fn legend_flows_into_rows() {
        let f = flow(&[100.0, 100.0, 100.0], 250.0, 10.0);
        assert_eq!(f, vec![(0, 0.0), (0, 110.0), (1, 0.0)]);
        assert_eq!(flow(&[400.0], 250.0, 10.0), vec![(0, 0.0)]);
    }
}
