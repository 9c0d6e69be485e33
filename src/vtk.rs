//! Particle fields as legacy ASCII VTK files (`.vtk`), which ParaView and VisIt open.
//!
//! [`write_points`] writes a `DATASET UNSTRUCTURED_GRID` with one `POINTS` entry and one vertex
//! cell (`VTK_VERTEX`, type 1) per particle, so the particles render as points without a glyph
//! filter, and one `POINT_DATA` `SCALARS` array per field. (An unstructured grid rather than
//! polydata, because more readers take it: ParaView, VisIt, and meshio, which has no polydata
//! reader.) It is generic over the dimension `D` = 1, 2, 3:
//! missing coordinates are written as zero. [`read_points`] parses such a file back (the
//! subset written here), for tests and for tools that post-process results.
//!
//! ```
//! use msph::vtk::{read_points, write_points};
//!
//! let pos = vec![[0.0, 0.0], [1.0, 0.5]];
//! let u = vec![1.0, 2.0];
//! let mut buf = Vec::new();
//! write_points(&mut buf, "two particles", &pos, &[("u", &u)])?;
//! let back = read_points(buf.as_slice())?;
//! assert_eq!(back.positions, vec![[0.0, 0.0, 0.0], [1.0, 0.5, 0.0]]);
//! assert_eq!(back.fields[0].1, u);
//! # Ok::<(), msph::vtk::VtkError>(())
//! ```

use std::io::{BufRead, BufReader, BufWriter, Read, Write};
use std::path::Path;
use thiserror::Error;

/// Why a VTK file could not be written or read.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum VtkError {
    /// An I/O error.
    #[error("VTK I/O: {0}")]
    Io(#[from] std::io::Error),
    /// A field does not have one value per particle.
    #[error("field {name}: {found} values for {expected} particles")]
    FieldLength {
        /// The field.
        name: String,
        /// The number of particles.
        expected: usize,
        /// The number of values given.
        found: usize,
    },
    /// A field name that VTK cannot hold (empty, or with whitespace).
    #[error("field name {0:?} is empty or contains whitespace; VTK names are single words")]
    BadName(String),
    /// A dimension other than 1, 2, 3.
    #[error("dimension {0}: VTK points have 1, 2 or 3 coordinates")]
    BadDimension(usize),
    /// The file is not in the format written by [`write_points`].
    #[error("line {line}: {message}")]
    Parse {
        /// The line number (from 1).
        line: usize,
        /// What was wrong.
        message: String,
    },
}

/// The contents of a legacy VTK point file, as read by [`read_points`].
#[derive(Clone, Debug, PartialEq)]
pub struct VtkPoints {
    /// The title line.
    pub title: String,
    /// The points, always with three coordinates.
    pub positions: Vec<[f64; 3]>,
    /// The number of vertex cells (`CELLS`, or `VERTICES` in polydata).
    pub vertices: usize,
    /// The point fields, by name, in file order.
    pub fields: Vec<(String, Vec<f64>)>,
}

/// Writes particles and their scalar fields as a legacy ASCII VTK unstructured grid of vertices. The title is cut to
/// one line of at most 255 characters, as the format requires.
///
/// # Errors
/// [`VtkError::FieldLength`], [`VtkError::BadName`], [`VtkError::BadDimension`] or an I/O
/// error.
pub fn write_points<const D: usize, W: Write>(
    out: W,
    title: &str,
    positions: &[[f64; D]],
    fields: &[(&str, &[f64])],
) -> Result<(), VtkError> {
    if !(1..=3).contains(&D) {
        return Err(VtkError::BadDimension(D));
    }
    let n = positions.len();
    for (name, v) in fields {
        if name.is_empty() || name.chars().any(char::is_whitespace) {
            return Err(VtkError::BadName(name.to_string()));
        }
        if v.len() != n {
            return Err(VtkError::FieldLength {
                name: name.to_string(),
                expected: n,
                found: v.len(),
            });
        }
    }
    let mut w = BufWriter::new(out);
    let title: String = title
        .chars()
        .map(|c| if c == '\n' || c == '\r' { ' ' } else { c })
        .take(255)
        .collect();
    writeln!(w, "# vtk DataFile Version 3.0")?;
    writeln!(w, "{title}")?;
    writeln!(w, "ASCII")?;
    writeln!(w, "DATASET UNSTRUCTURED_GRID")?;
    writeln!(w, "POINTS {n} double")?;
    for p in positions {
        let mut q = [0.0; 3];
        q[..D].copy_from_slice(p);
        writeln!(w, "{:e} {:e} {:e}", q[0], q[1], q[2])?;
    }
    writeln!(w, "CELLS {n} {}", 2 * n)?;
    for i in 0..n {
        writeln!(w, "1 {i}")?;
    }
    writeln!(w, "CELL_TYPES {n}")?;
    for _ in 0..n {
        writeln!(w, "1")?;
    }
    if !fields.is_empty() {
        writeln!(w, "POINT_DATA {n}")?;
        for (name, v) in fields {
            writeln!(w, "SCALARS {name} double 1")?;
            writeln!(w, "LOOKUP_TABLE default")?;
            for x in v.iter() {
                writeln!(w, "{x:e}")?;
            }
        }
    }
    w.flush()?;
    Ok(())
}

/// [`write_points`] to a file at `path` (created or truncated).
///
/// # Errors
/// As [`write_points`].
pub fn write_points_file<const D: usize>(
    path: impl AsRef<Path>,
    title: &str,
    positions: &[[f64; D]],
    fields: &[(&str, &[f64])],
) -> Result<(), VtkError> {
    let f = std::fs::File::create(path)?;
    write_points(f, title, positions, fields)
}

struct Lines<R: BufRead> {
    inner: std::io::Lines<R>,
    line: usize,
}

impl<R: BufRead> Lines<R> {
    fn next_line(&mut self) -> Result<String, VtkError> {
        self.line += 1;
        match self.inner.next() {
            Some(l) => Ok(l?),
            None => Err(self.err("unexpected end of file")),
        }
    }
    /// The next line that is not blank.
    fn next_content(&mut self) -> Result<Option<String>, VtkError> {
        for l in self.inner.by_ref() {
            self.line += 1;
            let l = l?;
            if !l.trim().is_empty() {
                return Ok(Some(l));
            }
        }
        Ok(None)
    }
    fn err(&self, m: impl Into<String>) -> VtkError {
        VtkError::Parse {
            line: self.line,
            message: m.into(),
        }
    }
    fn number<T: std::str::FromStr>(&self, s: Option<&str>, what: &str) -> Result<T, VtkError> {
        s.and_then(|s| s.parse().ok())
            .ok_or_else(|| self.err(format!("expected {what}")))
    }
}

/// Reads a file in the format of [`write_points`] (or the same as `POLYDATA` with `VERTICES`):
/// the header, the points, the cells and every `SCALARS` array with one component. Counts are
/// checked against the declared sizes, and every cell must be a vertex.
///
/// # Errors
/// [`VtkError::Parse`] naming the line, or an I/O error.
pub fn read_points<R: Read>(input: R) -> Result<VtkPoints, VtkError> {
    let mut l = Lines {
        inner: BufReader::new(input).lines(),
        line: 0,
    };
    let magic = l.next_line()?;
    if !magic.starts_with("# vtk DataFile Version") {
        return Err(l.err("not a legacy VTK file"));
    }
    let title = l.next_line()?;
    if l.next_line()?.trim() != "ASCII" {
        return Err(l.err("only ASCII files are read"));
    }
    let dataset = l.next_line()?;
    if !matches!(
        dataset.trim(),
        "DATASET UNSTRUCTURED_GRID" | "DATASET POLYDATA"
    ) {
        return Err(l.err("expected DATASET UNSTRUCTURED_GRID or POLYDATA"));
    }
    let head = l.next_line()?;
    let mut t = head.split_whitespace();
    if t.next() != Some("POINTS") {
        return Err(l.err("expected POINTS"));
    }
    let n: usize = l.number(t.next(), "a point count")?;
    let mut positions = Vec::with_capacity(n);
    for _ in 0..n {
        let s = l.next_line()?;
        let mut t = s.split_whitespace();
        let mut p = [0.0; 3];
        for c in p.iter_mut() {
            *c = l.number(t.next(), "three coordinates")?;
        }
        positions.push(p);
    }
    let mut vertices = 0;
    let mut fields = Vec::new();
    while let Some(s) = l.next_content()? {
        let mut t = s.split_whitespace();
        match t.next() {
            Some("VERTICES") | Some("CELLS") => {
                vertices = l.number(t.next(), "a cell count")?;
                let size: usize = l.number(t.next(), "a cell list size")?;
                let mut read = 0;
                for _ in 0..vertices {
                    let c = l.next_line()?;
                    let k = c.split_whitespace().count();
                    if k != 2 || !c.trim_start().starts_with('1') {
                        return Err(l.err("only vertex cells (one point each) are read"));
                    }
                    read += k;
                }
                if read != size {
                    return Err(l.err(format!("cell list has {read} entries, declared {size}")));
                }
            }
            Some("CELL_TYPES") => {
                let m: usize = l.number(t.next(), "a cell-type count")?;
                for _ in 0..m {
                    if l.next_line()?.trim() != "1" {
                        return Err(l.err("only VTK_VERTEX (1) cells are read"));
                    }
                }
            }
            Some("POINT_DATA") => {
                let m: usize = l.number(t.next(), "a point-data count")?;
                if m != n {
                    return Err(l.err(format!("POINT_DATA {m} for {n} points")));
                }
            }
            Some("SCALARS") => {
                let name = t
                    .next()
                    .ok_or_else(|| l.err("expected a field name"))?
                    .to_string();
                let _ty = t.next();
                if let Some(nc) = t.next()
                    && nc != "1"
                {
                    return Err(l.err("only one-component scalars are read"));
                }
                let lt = l.next_line()?;
                if !lt.starts_with("LOOKUP_TABLE") {
                    return Err(l.err("expected LOOKUP_TABLE"));
                }
                let mut v = Vec::with_capacity(n);
                while v.len() < n {
                    let s = l.next_line()?;
                    for x in s.split_whitespace() {
                        v.push(l.number(Some(x), "a value")?);
                    }
                }
                if v.len() != n {
                    return Err(l.err(format!("field {name}: {} values for {n} points", v.len())));
                }
                fields.push((name, v));
            }
            Some(other) => return Err(l.err(format!("unexpected section {other}"))),
            None => {}
        }
    }
    Ok(VtkPoints {
        title,
        positions,
        vertices,
        fields,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_3d_exact() {
        // `{:e}` prints the shortest representation that parses back exactly.
        let pos: Vec<[f64; 3]> = (0..7)
            .map(|i| [i as f64 / 3.0, (i * i) as f64 * 1e-7, -(i as f64).sqrt()])
            .collect();
        let a: Vec<f64> = pos.iter().map(|p| p[0].sin()).collect();
        let b: Vec<f64> = pos.iter().map(|p| p[2] * 1e300).collect();
        let mut buf = Vec::new();
        write_points(&mut buf, "line1\nline2", &pos, &[("a", &a), ("err", &b)]).unwrap();
        let r = read_points(buf.as_slice()).unwrap();
        assert_eq!(r.title, "line1 line2");
        assert_eq!(r.positions, pos);
        assert_eq!(r.vertices, 7);
        assert_eq!(r.fields.len(), 2);
        assert_eq!(r.fields[0], ("a".to_string(), a));
        assert_eq!(r.fields[1], ("err".to_string(), b));
        let text = String::from_utf8(buf).unwrap();
        assert!(text.contains("POINTS 7 double\n"));
        assert!(text.contains("DATASET UNSTRUCTURED_GRID\n"));
        assert!(text.contains("CELLS 7 14\n"));
        assert!(text.contains("CELL_TYPES 7\n1\n"));
        assert!(text.contains("POINT_DATA 7\nSCALARS a double 1\nLOOKUP_TABLE default\n"));
    }

    #[test]
    fn lower_dimensions_are_padded() {
        let mut buf = Vec::new();
        write_points::<1, _>(&mut buf, "1d", &[[2.0]], &[]).unwrap();
        let r = read_points(buf.as_slice()).unwrap();
        assert_eq!(r.positions, vec![[2.0, 0.0, 0.0]]);
        assert!(r.fields.is_empty());
    }

    #[test]
    fn bad_input_is_rejected() {
        let mut buf = Vec::new();
        let e = write_points(&mut buf, "t", &[[0.0, 0.0]], &[("u", &[1.0, 2.0])]).unwrap_err();
        assert!(matches!(
            e,
            VtkError::FieldLength {
                expected: 1,
                found: 2,
                ..
            }
        ));
        let e = write_points(&mut buf, "t", &[[0.0, 0.0]], &[("my field", &[1.0])]).unwrap_err();
        assert!(matches!(e, VtkError::BadName(_)));
        let text =
            "# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\nPOINTS 2 double\n0 0 0\n";
        assert!(matches!(
            read_points(text.as_bytes()),
            Err(VtkError::Parse { line: 7, .. })
        ));
    }
}
