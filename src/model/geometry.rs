//! Geometry from Table I (docs/model.md §2): fixed ends `P_i`, drum offsets
//! `r_i = P_i + (P_i→A_i)`, static lengths `L_i` (Eqs. 14–15), and the
//! closure error of `|r_i|` against the drum radius `a`.
//!
//! | i | element  | P_i         | static P_i→A_i |
//! |---|----------|-------------|----------------|
//! | 1 | spring 1 | (−d1, +d2)  | (+H1, −V1)     |
//! | 2 | spring 2 | (+d1, +d2)  | (−H1, −V1)     |
//! | 3 | damper 1 | (+d4, −d3)  | (−H2, +V2)     |
//! | 4 | damper 2 | (−d4, −d3)  | (+H2, +V2)     |

use serde::Serialize;

use super::params::Params;

/// Element kinds: 1, 2 springs; 3, 4 dampers.
pub const IS_SPRING: [bool; 4] = [true, true, false, false];

/// The four elements' geometry.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Geometry {
    /// Fixed (cabinet) ends `P_i`, `(y, z)` from C, m.
    pub p: [[f64; 2]; 4],
    /// Drum-side ends `r_i`, as `(y, z)` offsets from the drum centre C in
    /// the static state, m.
    pub r: [[f64; 2]; 4],
    /// Static element lengths `L_i`, m (Eqs. 14–15).
    pub l0: [f64; 4],
}

impl Geometry {
    /// The four elements' ends and static lengths from Table I's extents
    /// and distances.
    pub fn new(q: &Params) -> Self {
        let p = [[-q.d1, q.d2], [q.d1, q.d2], [q.d4, -q.d3], [-q.d4, -q.d3]];
        let pa = [[q.H1, -q.V1], [-q.H1, -q.V1], [-q.H2, q.V2], [q.H2, q.V2]];
        let mut r = [[0.0; 2]; 4];
        let mut l0 = [0.0; 4];
        for i in 0..4 {
            r[i] = [p[i][0] + pa[i][0], p[i][1] + pa[i][1]];
            l0[i] = (pa[i][0] * pa[i][0] + pa[i][1] * pa[i][1]).sqrt();
        }
        Self { p, r, l0 }
    }

    /// `|r_i|`, the distance from C to each attachment point.
    pub fn radii(&self) -> [f64; 4] {
        self.r.map(|r| (r[0] * r[0] + r[1] * r[1]).sqrt())
    }

    /// `|r_i| − a` per element: how far the table's geometry is from closing
    /// on the drum radius (Table I: +2.8e-5 m for springs, +6.9e-3 m for dampers).
    pub fn closure(&self, a: f64) -> [f64; 4] {
        self.radii().map(|r| r - a)
    }
}
