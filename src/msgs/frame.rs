//! The full-resolution particle frame of the iceoryx2 service: a `#[repr(C)]` header naming
//! the layout, then structure-of-arrays columns, each padded to 8 bytes.
//!
//! Columns, in order, `particle_count` values each: x, y, vx, vy, pressure, density,
//! temperature (little-endian f32; temperature NaN until the thermal module exists), then
//! phase and id (little-endian u32). Consumers in C, C++ or Python read the header with the
//! same field layout (72 bytes, no padding) and step through the columns.

use crate::Simulation;

/// The name in every frame header (NUL-padded to 32 bytes).
pub const FRAME_TYPE_NAME: &str = "bubbly/ParticleFrame/v1";

/// Column names, in order.
pub const FRAME_COLUMNS: [&str; 9] = [
    "x",
    "y",
    "vx",
    "vy",
    "pressure",
    "density",
    "temperature",
    "phase",
    "id",
];

/// The header at the start of every frame.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameHeader {
    /// [`FRAME_TYPE_NAME`], NUL-padded.
    pub type_name: [u8; 32],
    /// Size of this header in bytes (72).
    pub header_size: u32,
    /// Number of columns that follow (9).
    pub column_count: u32,
    /// Particles per column.
    pub particle_count: u64,
    /// Solver step.
    pub step: u64,
    /// Simulation time in s.
    pub sim_time: f64,
    /// Bytes from the start of one column to the next (4 × count rounded up to 8).
    pub column_stride: u64,
}

const _: () = assert!(std::mem::size_of::<FrameHeader>() == 72);

impl FrameHeader {
    /// Size of a whole frame of `n` particles.
    pub fn frame_size(n: usize) -> usize {
        std::mem::size_of::<FrameHeader>() + FRAME_COLUMNS.len() * column_stride(n)
    }

    /// The header's bytes (little endian, as in memory on the supported targets).
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(72);
        out.extend_from_slice(&self.type_name);
        out.extend_from_slice(&self.header_size.to_le_bytes());
        out.extend_from_slice(&self.column_count.to_le_bytes());
        out.extend_from_slice(&self.particle_count.to_le_bytes());
        out.extend_from_slice(&self.step.to_le_bytes());
        out.extend_from_slice(&self.sim_time.to_le_bytes());
        out.extend_from_slice(&self.column_stride.to_le_bytes());
        out
    }

    /// Reads a header from the start of a frame.
    pub fn from_bytes(b: &[u8]) -> Option<FrameHeader> {
        if b.len() < 72 {
            return None;
        }
        let u32_at = |k: usize| u32::from_le_bytes(b[k..k + 4].try_into().unwrap());
        let u64_at = |k: usize| u64::from_le_bytes(b[k..k + 8].try_into().unwrap());
        Some(FrameHeader {
            type_name: b[..32].try_into().unwrap(),
            header_size: u32_at(32),
            column_count: u32_at(36),
            particle_count: u64_at(40),
            step: u64_at(48),
            sim_time: f64::from_bits(u64_at(56)),
            column_stride: u64_at(64),
        })
    }
}

fn column_stride(n: usize) -> usize {
    (4 * n).div_ceil(8) * 8
}

/// The float columns of particle `i`: x, y, vx, vy, pressure, density, temperature (NaN).
pub fn particle_floats(sim: &Simulation, i: usize) -> [f32; 7] {
    let p = sim.solver().particles();
    [
        p.pos[i].x as f32,
        p.pos[i].y as f32,
        p.vel[i].x as f32,
        p.vel[i].y as f32,
        p.pressure[i] as f32,
        sim.solver().density(i) as f32,
        f32::NAN,
    ]
}

/// Writes the frame of the current state into `out`, which must be
/// [`FrameHeader::frame_size`] bytes long.
pub fn write_frame(sim: &Simulation, out: &mut [u8]) {
    let p = sim.solver().particles();
    let n = p.n_fluid;
    let stride = column_stride(n);
    let mut type_name = [0u8; 32];
    type_name[..FRAME_TYPE_NAME.len()].copy_from_slice(FRAME_TYPE_NAME.as_bytes());
    let header = FrameHeader {
        type_name,
        header_size: 72,
        column_count: FRAME_COLUMNS.len() as u32,
        particle_count: n as u64,
        step: sim.solver().step_count(),
        sim_time: sim.time(),
        column_stride: stride as u64,
    };
    out[..72].copy_from_slice(&header.to_bytes());
    let (_, body) = out.split_at_mut(72);
    for column in body.chunks_exact_mut(stride) {
        column[4 * n..].fill(0); // padding
    }
    let mut put = |column: usize, i: usize, bytes: [u8; 4]| {
        let at = column * stride + 4 * i;
        body[at..at + 4].copy_from_slice(&bytes);
    };
    for i in 0..n {
        for (k, v) in particle_floats(sim, i).into_iter().enumerate() {
            put(k, i, v.to_le_bytes());
        }
        put(7, i, (p.phase[i] as u32).to_le_bytes());
        put(8, i, p.id[i].to_le_bytes());
    }
}
