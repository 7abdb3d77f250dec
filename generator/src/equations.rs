//! The equations of motion in readable form, one line per DOF in terms of the named
//! parameters (like the thesis's appendix D), for an engineer to audit.

use std::fmt::Write;

use crate::model::ParameterSet;
use crate::poly::Poly;
use crate::Reeving;

const INPUTS: [&str; 9] = ["x", "z", "theta", "x'", "z'", "theta'", "x''", "z''", "theta''"];

/// One term `coef var` as (negative, text): a single-term coefficient carries its sign
/// out (so the line reads `- 0.59 K2 alpha_25`), a sum is put in parentheses.
fn term(out: &mut Vec<(bool, String)>, coef: &Poly, var: &str, names: &dyn Fn(usize) -> String) {
    if coef.is_zero() {
        return;
    }
    let single = coef.terms().count() == 1;
    let negative = single && coef.terms().all(|(_, c)| c < 0.0);
    let c = if negative { coef.scaled(-1.0) } else { coef.clone() };
    let c = c.render_short(names, " ");
    let c = if single { c } else { format!("({c})") };
    out.push((negative, if var.is_empty() { c } else { format!("{c} {var}") }));
}

fn join(terms: &[(bool, String)]) -> String {
    let mut s = String::new();
    for (k, (negative, t)) in terms.iter().enumerate() {
        match (k, negative) {
            (0, false) => {}
            (0, true) => s.push_str("-"),
            (_, false) => s.push_str(" + "),
            (_, true) => s.push_str(" - "),
        }
        s.push_str(t);
    }
    if s.is_empty() {
        "0".into()
    } else {
        s
    }
}

/// Render the equations of `reeving` (with the parameter values of `set` listed).
pub fn render(reeving: &Reeving, set: Option<&ParameterSet>) -> String {
    let m = &reeving.model;
    let eq = &reeving.equations;
    let names = |i: usize| m.parameters[i].name.clone();
    let values = m.parameter_values(set);
    let dofs = m.dof_names();
    let mut s = String::new();
    let _ = writeln!(s, "Equations of motion of '{}' ({}, sha256 {})", m.name, m.file.display(), m.sha256);
    let _ = writeln!(s, "Derived by hangoff-generator {} from the energies of model.md.", env!("CARGO_PKG_VERSION"));
    let _ = writeln!(s);
    let _ = writeln!(s, "  M q'' + D q' + K q = f_g + B u");
    let _ = writeln!(s, "  q = ({})  [rad]", dofs.join(", "));
    let _ = writeln!(s, "  x, z, theta: ship surge [m], heave [m], pitch [rad] at its CoG; ' and '' are time derivatives");
    let _ = writeln!(s);
    let _ = writeln!(s, "Parameters{}:", set.map_or(String::new(), |s| format!(" (set '{}')", s.name)));
    for (p, v) in m.parameters.iter().zip(&values) {
        let _ = writeln!(s, "  {:<12} = {:<12} {:<10} {}", p.name, crate::poly::format_number(*v), p.unit, p.description);
    }
    let _ = writeln!(s);
    let _ = writeln!(s, "Damping D: {} (models defined: {})", m.damping_for(set).name(),
        m.damping.available().iter().map(|k| k.name()).collect::<Vec<_>>().join(", "));
    if let Some((a, b)) = &m.damping.viscous {
        let _ = writeln!(s, "  viscous: D[phi,phi] = {}, D[alpha,alpha] = {}", a.render_short(&names, " "), b.render_short(&names, " "));
    }
    if let Some(r) = &m.damping.modal {
        for r in r {
            let last = r.last.map_or("last".to_string(), |l| l.to_string());
            let _ = writeln!(s, "  modal: modes {}..{}: zeta = {}", r.first, last, r.zeta.render_short(&names, " "));
        }
    }
    if let Some((a, b)) = &m.damping.rayleigh {
        let _ = writeln!(s, "  rayleigh: D = ({}) M + ({}) K", a.render_short(&names, " "), b.render_short(&names, " "));
    }
    if let Some(b) = &m.damping.rope {
        let _ = writeln!(s, "  rope: c_j = ({}) k_j on every segment", b.render_short(&names, " "));
    }
    let _ = writeln!(s);
    let buoyant = m.buoyant_parts();
    if buoyant.is_empty() {
        let _ = writeln!(s, "Static buoyancy: no part declares a displaced volume (f_g is gravity alone).");
    } else {
        let _ = writeln!(s, "Static buoyancy (added to f_g: -rho g V (c - A)_x of each part's piece below water_level):");
        for b in &buoyant {
            let shape = match b.shape {
                hangoff_linear::BuoyantShape::Rod { from, to, volume_per_m } => format!(
                    "rod from [{}, {}] to [{}, {}], {} m3/m",
                    crate::poly::format_number(from[0]), crate::poly::format_number(from[1]),
                    crate::poly::format_number(to[0]), crate::poly::format_number(to[1]),
                    crate::poly::format_number(volume_per_m)
                ),
                hangoff_linear::BuoyantShape::Point { at, volume } => format!(
                    "point at [{}, {}], {} m3",
                    crate::poly::format_number(at[0]), crate::poly::format_number(at[1]),
                    crate::poly::format_number(volume)
                ),
            };
            let _ = writeln!(s, "  {}: {shape}", b.name);
        }
    }
    let _ = writeln!(s);
    let _ = writeln!(s, "Equations (undamped part; add D q' as above):");
    for i in 0..dofs.len() {
        let mut lhs = Vec::new();
        for j in 0..dofs.len() {
            term(&mut lhs, &eq.mass[i][j], &format!("{}''", dofs[j]), &names);
        }
        for j in 0..dofs.len() {
            term(&mut lhs, &eq.stiffness[i][j], &dofs[j], &names);
        }
        let mut rhs = Vec::new();
        term(&mut rhs, &eq.gravity[i], "", &names);
        for k in 0..9 {
            term(&mut rhs, &eq.input[i][k], INPUTS[k], &names);
        }
        let _ = writeln!(s, "  [{}] {} = {}", dofs[i], join(&lhs), join(&rhs));
    }
    let _ = writeln!(s);
    let _ = writeln!(s, "Outputs [N] (tension positive):");
    for r in &eq.outputs {
        let mut t = Vec::new();
        for j in 0..dofs.len() {
            term(&mut t, &r.q[j], &dofs[j], &names);
        }
        for k in 0..9 {
            term(&mut t, &r.u[k], INPUTS[k], &names);
        }
        let _ = writeln!(s, "  {} = {}", r.name, join(&t));
    }
    s
}
