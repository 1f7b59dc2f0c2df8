//! Tecplot ASCII (`.dat`): one finite-element zone `ZONETYPE=FETRIANGLE`, point packing,
//! variables X, Y, Z then the point-data fields (vectors as three variables each).
//!
//! Numbers are written with round-trip precision; connectivity is 1-based. Write only.

use crate::text::float;
use crate::{PointData, Surface};
use std::io::Write;

pub(crate) fn write(w: &mut dyn Write, s: &Surface, pd: &PointData) -> std::io::Result<()> {
    let mut names: Vec<String> = vec!["X".into(), "Y".into(), "Z".into()];
    for (name, _) in &pd.vectors {
        for c in ["x", "y", "z"] {
            names.push(format!("{name}_{c}"));
        }
    }
    for (name, _) in &pd.scalars {
        names.push(name.clone());
    }
    writeln!(w, "TITLE = \"erythro membrane mesh (SI units)\"")?;
    let quoted: Vec<String> = names.iter().map(|n| format!("\"{n}\"")).collect();
    writeln!(w, "VARIABLES = {}", quoted.join(", "))?;
    writeln!(
        w,
        "ZONE T=\"membrane\", NODES={}, ELEMENTS={}, DATAPACKING=POINT, ZONETYPE=FETRIANGLE",
        s.positions.len(),
        s.faces.len()
    )?;
    for (i, p) in s.positions.iter().enumerate() {
        let mut line = format!("{} {} {}", float(p.x), float(p.y), float(p.z));
        for (_, v) in &pd.vectors {
            let v = v[i];
            line.push_str(&format!(" {} {} {}", float(v.x), float(v.y), float(v.z)));
        }
        for (_, v) in &pd.scalars {
            line.push(' ');
            line.push_str(&float(v[i]));
        }
        writeln!(w, "{line}")?;
    }
    for f in s.faces {
        writeln!(w, "{} {} {}", f[0] + 1, f[1] + 1, f[2] + 1)?;
    }
    Ok(())
}
