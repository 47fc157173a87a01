//! Particle snapshots as legacy VTK polydata, which ParaView and VisIt open directly.
//!
//! The legacy ASCII format is a few lines of text: points, one vertex cell per point, and the
//! point fields. Written by hand because it is simpler than any dependency that would do it.

use crate::solver::Particles;
use std::io::{self, BufWriter, Write};
use std::path::Path;

/// Write the fluid particles (z = 0) with pressure, velocity and the free-surface flag.
pub fn write_particles(path: &Path, particles: &Particles<'_>, time: f64) -> io::Result<()> {
    let mut w = BufWriter::new(std::fs::File::create(path)?);
    write_to(&mut w, particles, time)?;
    w.flush()
}

/// The same, into any writer.
pub fn write_to(w: &mut impl Write, particles: &Particles<'_>, time: f64) -> io::Result<()> {
    let n = particles.x.len();
    writeln!(w, "# vtk DataFile Version 3.0")?;
    writeln!(w, "pipe_isph particles, t = {time:.6} s")?;
    writeln!(w, "ASCII")?;
    writeln!(w, "DATASET POLYDATA")?;
    writeln!(w, "FIELD FieldData 1\nTIME 1 1 double\n{time:.9e}")?;
    writeln!(w, "POINTS {n} double")?;
    for (x, y) in particles.x.iter().zip(particles.y) {
        writeln!(w, "{x:.9e} {y:.9e} 0")?;
    }
    writeln!(w, "VERTICES {n} {}", 2 * n)?;
    for i in 0..n {
        writeln!(w, "1 {i}")?;
    }
    writeln!(w, "POINT_DATA {n}")?;
    writeln!(w, "SCALARS pressure double 1\nLOOKUP_TABLE default")?;
    for p in particles.p {
        writeln!(w, "{p:.9e}")?;
    }
    writeln!(w, "SCALARS free_surface int 1\nLOOKUP_TABLE default")?;
    for f in particles.free_surface {
        writeln!(w, "{f}")?;
    }
    writeln!(w, "VECTORS velocity double")?;
    for (u, v) in particles.u.iter().zip(particles.v) {
        writeln!(w, "{u:.9e} {v:.9e} 0")?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_every_particle_and_field() {
        let x = [0.0, 1.0];
        let y = [0.5, 0.25];
        let fs = [0u8, 1];
        let parts = Particles { x: &x, y: &y, u: &x, v: &y, p: &y, free_surface: &fs };
        let mut out = Vec::new();
        write_to(&mut out, &parts, 0.5).unwrap();
        let text = String::from_utf8(out).unwrap();
        assert!(text.contains("POINTS 2 double"));
        assert!(text.contains("VERTICES 2 4"));
        assert!(text.contains("SCALARS pressure double 1"));
        assert!(text.contains("VECTORS velocity double"));
        assert_eq!(text.lines().filter(|l| l.starts_with("1 ")).count(), 2);
    }
}
