//! The camera's change map as the Gymnasium envs give it, and a goal given
//! as its change image (`reset(options={"goal": image})`), for
//! `cgrail/Reach-v0` ([`crate::env`]) and `cgrail/OpenEnded-v0`
//! ([`crate::open`]).
//!
//! - **The packed map** ([`PACKED_SHAPE`]: uint8 (60, 10)): the 80x60
//!   binary change map, 8 pixels a byte. Row `y` of the image is row `y`;
//!   pixel `x` is bit `7 - x % 8` (the high bit first) of byte `x / 8`, so
//!   numpy's `np.unpackbits(packed, axis=-1)` is the (60, 80) map of 0 and
//!   1, on one map or a batch. The paper's map is normalised to norm 1
//!   (every active pixel `1/sqrt(n)`), which the bits give: `m / sqrt(m.sum())`.
//! - **A sphere's change image** ([`GoalImages`]): the change map lighting
//!   sphere `s` makes with nothing in front of it (no obstacle, both arms
//!   out of the camera's view). A map the world reports when a scoop lights
//!   `s` is part of it: the pixels the scoop's arm or an obstacle hides do
//!   not change.
//! - **Matching** ([`GoalImages::goal_of`]): an image is sphere `s`'s when
//!   every one of its active pixels is on `s`'s change image or next to one
//!   of its pixels (the one-pixel tolerance of the agent's goal matching,
//!   `cgrail::agent::goals`). The spheres' images are at least 7 pixels
//!   apart, so at most one sphere matches; an empty image, or one with a
//!   pixel near no sphere's, or across two spheres, matches none, and the
//!   error says which.
//!
//! # Design
//!
//! The dense float64 map (37.5 KiB per world per step, almost always zero)
//! made `Reach-v0`'s vector env about 4 times slower; the packed map is
//! 600 bytes and costs it 3 to 6% (`python/benches/change_map_steps.py`).

use cgrail::sim::{ArmPose, ChangeMap, Frame, HEIGHT, N_SPHERES, PIXELS, WIDTH, World};
use numpy::PyArray2;
use numpy::ndarray::Array2;
use pyo3::prelude::*;

/// Bytes of one row of the packed map.
pub const ROW_BYTES: usize = WIDTH / 8;
/// Bytes of one packed map.
pub const PACKED: usize = HEIGHT * ROW_BYTES;
/// The packed map's shape.
pub const PACKED_SHAPE: (usize, usize) = (HEIGHT, ROW_BYTES);

/// Write `map` into the zeroed `out` ([`PACKED`] bytes), packed (see the module doc).
pub fn pack_into(map: &ChangeMap, out: &mut [u8]) {
    for p in map.active() {
        // WIDTH is a multiple of 8: pixel (x, y) = p is bit 7 - p % 8 of byte p / 8.
        out[p / 8] |= 0x80 >> (p % 8);
    }
}

/// `map` packed, as a new numpy array (60, 10).
pub fn packed<'py>(py: Python<'py>, map: &ChangeMap) -> Bound<'py, PyArray2<u8>> {
    let mut bytes = vec![0u8; PACKED];
    pack_into(map, &mut bytes);
    let a = Array2::from_shape_vec(PACKED_SHAPE, bytes).expect("60 x 10 bytes");
    PyArray2::from_owned_array(py, a)
}

/// The active pixels of a packed map (row-major indices).
fn unpack(bytes: &[u8]) -> impl Iterator<Item = usize> + '_ {
    (0..PIXELS).filter(|&p| bytes[p / 8] & (0x80 >> (p % 8)) != 0)
}

/// Every sphere's change image in one world's camera (see the module doc).
#[derive(Clone, Debug)]
pub struct GoalImages {
    images: [ChangeMap; N_SPHERES],
}

impl GoalImages {
    /// The change images of `world`'s spheres: its camera's frames of context
    /// 0 (no obstacle) before and after each sphere lights, with both arms
    /// behind the camera.
    pub fn new(world: &World) -> Self {
        let (camera, scene) = (world.camera(), world.scene());
        let eye = camera.eye();
        // Beyond the camera, away from a sphere (which it sees): no ray meets an arm there.
        let away = eye + (eye - scene.spheres[0]) * 10.0;
        debug_assert!(camera.project(&away).is_none());
        let pose = ArmPose {
            shoulder: away,
            elbow: away,
            wrist: away,
            scoop: away,
        };
        let images = std::array::from_fn(|s| {
            let (mut before, mut after) = (Frame::new(), Frame::new());
            let mut lit = [false; N_SPHERES];
            camera.render(scene, 0, &lit, &[pose; 2], &mut before);
            lit[s] = true;
            camera.render(scene, 0, &lit, &[pose; 2], &mut after);
            ChangeMap::between(&before, &after).expect("a lit sphere changes the camera's image")
        });
        GoalImages { images }
    }

    /// The three images packed: uint8 (3, 60, 10).
    pub fn packed<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray3<u8>> {
        let mut bytes = vec![0u8; N_SPHERES * PACKED];
        for (s, m) in self.images.iter().enumerate() {
            pack_into(m, &mut bytes[s * PACKED..(s + 1) * PACKED]);
        }
        let a = numpy::ndarray::Array3::from_shape_vec((N_SPHERES, HEIGHT, ROW_BYTES), bytes)
            .expect("3 x 60 x 10 bytes");
        numpy::PyArray3::from_owned_array(py, a)
    }

    /// The sphere whose change image the packed map `bytes` ([`PACKED`]
    /// bytes) is (see the module doc), or why none is.
    pub fn goal_of(&self, bytes: &[u8]) -> Result<u8, String> {
        let near = |s: usize, p: usize| {
            let (x, y) = ((p % WIDTH) as isize, (p / WIDTH) as isize);
            (-1..=1).any(|dy| {
                (-1..=1).any(|dx| {
                    let (u, v) = (x + dx, y + dy);
                    u >= 0 && v >= 0 && self.images[s].is_active_xy(u as usize, v as usize)
                })
            })
        };
        let (mut total, mut stray) = (0usize, 0usize);
        let mut hits = [0usize; N_SPHERES];
        for p in unpack(bytes) {
            total += 1;
            let mut any = false;
            for (s, h) in hits.iter_mut().enumerate() {
                if near(s, p) {
                    *h += 1;
                    any = true;
                }
            }
            stray += usize::from(!any);
        }
        let names = ["left", "centre", "right"];
        if total == 0 {
            return Err("an empty change image (no pixel changed) is no sphere's".into());
        }
        let touched: Vec<usize> = (0..N_SPHERES).filter(|&s| hits[s] > 0).collect();
        if stray > 0 {
            return Err(format!(
                "the change image matches no sphere's: {stray} of its {total} changed pixels are \
                 on no sphere's change image or next to one (env.unwrapped.goal_images holds \
                 each sphere's)"
            ));
        }
        match touched.as_slice() {
            [s] => Ok(*s as u8),
            _ => Err(format!(
                "the change image covers more than one sphere ({}): give one sphere's",
                touched
                    .iter()
                    .map(|&s| names[s])
                    .collect::<Vec<_>>()
                    .join(", ")
            )),
        }
    }
}
