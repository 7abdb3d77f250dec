//! Commands that look at the model a reeving file describes: `matrices`, `modes`,
//! `equations`, `static`.

use std::path::Path;

use anyhow::Context;
use clap::Subcommand;
use hangoff_generator::Reeving;
use hangoff_linear::{LinearModel, INPUT_NAMES};
use nalgebra::{DMatrix, DVector};
use serde_json::{json, Map, Value};

use crate::cli::VesselArgs;

#[derive(Subcommand)]
pub enum ModelCommand {
    /// Print the linearised model as JSON: M, D, K, f_gravity, B and the output rows (SI).
    Matrices {
        #[command(flatten)]
        vessel: VesselArgs,
    },
    /// Natural frequencies [Hz] (undamped and of the damped system), damping ratios and, per mode, the DOF with the largest share of its kinetic energy.
    Modes {
        #[command(flatten)]
        vessel: VesselArgs,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Print the equations of motion in readable form, one line per DOF.
    Equations {
        #[command(flatten)]
        vessel: VesselArgs,
    },
    /// The static equilibrium under gravity (thesis eq. 7.66): stinger angle, load-cell
    /// tensions and the total hang-off force.
    Static {
        #[command(flatten)]
        vessel: VesselArgs,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
}

/// Load a reeving file and the numeric model of one of its parameter sets.
pub fn load_model(path: &Path, set: Option<&str>) -> anyhow::Result<(Reeving, LinearModel)> {
    let reeving = Reeving::load(path)?;
    let s = reeving.set(set)?;
    let model = reeving.linear_model(s);
    crate::analyses::check_static_equilibrium(&model, &crate::analyses::set_label(path, set))?;
    Ok((reeving, model))
}

fn rows(m: &DMatrix<f64>) -> Value {
    Value::Array((0..m.nrows()).map(|i| json!(m.row(i).iter().copied().collect::<Vec<f64>>())).collect())
}

fn vector(v: &DVector<f64>) -> Value {
    json!(v.iter().copied().collect::<Vec<f64>>())
}

/// The JSON contract of `hangoff matrices` (README, issue 2): SI units, DOF order of model.md.
pub fn matrices_json(model: &LinearModel) -> anyhow::Result<Value> {
    let damping = model.damping_matrix().context("assembling the damping matrix")?;
    let mut outputs = Map::new();
    for o in &model.outputs {
        outputs.insert(o.name.clone(), json!({"q": vector(&o.q), "qd": vector(&o.qd), "u": vector(&o.u)}));
    }
    Ok(json!({
        "dofs": model.dof_names,
        "inputs": INPUT_NAMES,
        "M": rows(&model.mass),
        "D": rows(&damping),
        "K": rows(&model.stiffness),
        "f_gravity": vector(&model.gravity_force),
        "B": rows(&model.input_matrix),
        "outputs": Value::Object(outputs),
    }))
}

/// Static equilibrium for zero ship motion and the outputs there.
pub struct StaticState {
    pub q: DVector<f64>,
    /// (name, value [N]) for each contract output.
    pub outputs: Vec<(String, f64)>,
    pub min_tension: f64,
}

pub fn static_state(model: &LinearModel) -> anyhow::Result<StaticState> {
    let u0 = DVector::zeros(INPUT_NAMES.len());
    let q = hangoff_linear::static_equilibrium(model, &u0)?;
    let qd = DVector::zeros(q.len());
    let outputs = model.outputs.iter().map(|o| (o.name.clone(), o.eval(&q, &qd, &u0))).collect();
    let min_tension = model.segments.iter().map(|s| s.eval(&q, &qd, &u0)).fold(f64::INFINITY, f64::min);
    Ok(StaticState { q, outputs, min_tension })
}

impl ModelCommand {
    pub fn run(self) -> anyhow::Result<()> {
        match self {
            ModelCommand::Matrices { vessel: VesselArgs { reeving, set } } => {
                let (_, model) = load_model(&reeving, set.as_deref())?;
                println!("{}", serde_json::to_string_pretty(&matrices_json(&model)?)?);
            }
            ModelCommand::Modes { vessel: VesselArgs { reeving, set }, json } => {
                let (_, model) = load_model(&reeving, set.as_deref())?;
                let modes = hangoff_linear::modes::modes_faer(&model.mass, &model.stiffness)
                    .with_context(|| format!("{}: eigenproblem K x = w^2 M x", reeving.display()))?;
                let freqs = modes.frequencies_hz();
                let damping = model.damping_matrix()?;
                let damped = hangoff_linear::damped::damped_modes(&model.mass, &model.stiffness, &damping, &modes)
                    .with_context(|| format!("{}: eigenvalues of the damped system", reeving.display()))?;
                let table: Vec<(usize, f64, f64, String, f64)> = (0..modes.len())
                    .map(|i| {
                        let dof = hangoff_linear::dominant_dof(&modes, &model.mass, i);
                        (i + 1, freqs[i], damped[i].omega / (2.0 * std::f64::consts::PI), model.dof_names[dof].clone(), damped[i].zeta)
                    })
                    .collect();
                // The damped system's mode oscillates at |lambda| sqrt(1 - zeta^2) (Im lambda),
                // and not at all when overdamped.
                let oscillates = |fd: f64, z: f64| (z < 1.0).then(|| fd * (1.0 - z * z).sqrt());
                if json {
                    let v: Vec<Value> = table
                        .iter()
                        .map(|(i, f, fd, d, z)| json!({"mode": i, "frequency_hz": f, "damped_frequency_hz": fd, "oscillation_frequency_hz": oscillates(*fd, *z), "dominant_dof": d, "damping_ratio": z}))
                        .collect();
                    println!("{}", serde_json::to_string_pretty(&v)?);
                } else {
                    // Undamped frequencies (the thesis's), and the damped system's |lambda|,
                    // zeta and the frequency it oscillates at (docs/analyses.md): the first
                    // two differ where the damping couples the modes.
                    println!("{:>4}  {:>12}  {:>10}  {:>14}  {:>14}  {:>14}  {}", "mode", "frequency Hz", "period s", "damped Hz", "oscillates Hz", "damping ratio", "dominant DOF");
                    for (i, f, fd, d, z) in &table {
                        let osc = oscillates(*fd, *z).map_or("overdamped".to_string(), |o| format!("{o:.4}"));
                        println!("{i:>4}  {f:>12.4}  {:>10.4}  {fd:>14.4}  {osc:>14}  {z:>14.3e}  {d}", 1.0 / f);
                    }
                }
            }
            ModelCommand::Equations { vessel: VesselArgs { reeving, set } } => {
                let r = Reeving::load(&reeving)?;
                let s = r.set(set.as_deref())?;
                print!("{}", hangoff_generator::equations::render(&r, s));
            }
            ModelCommand::Static { vessel: VesselArgs { reeving, set }, json } => {
                let (file, model) = load_model(&reeving, set.as_deref())?;
                // load_model refused an equilibrium the linear model cannot describe.
                let st = static_state(&model)?;
                // load_model checked the set.
                let values = file.model.parameter_values(file.set(set.as_deref())?);
                let buoyancy = crate::analyses::buoyancy_of(&file, &values, &model);
                if json {
                    let mut m = Map::new();
                    m.insert("phi".into(), json!(st.q[0]));
                    for (n, v) in &st.outputs {
                        m.insert(n.clone(), json!(v));
                    }
                    m.insert("min_tension".into(), json!(st.min_tension));
                    m.insert("q".into(), vector(&st.q));
                    m.insert("buoyancy".into(), json!(buoyancy));
                    println!("{}", serde_json::to_string_pretty(&Value::Object(m))?);
                } else {
                    println!("static equilibrium of {}", crate::analyses::set_label(&reeving, set.as_deref()));
                    println!("  phi          = {:.6e} rad ({:.4} deg)", st.q[0], st.q[0].to_degrees());
                    for (n, v) in &st.outputs {
                        println!("  {n:<12} = {:.2} kN", v / 1e3);
                    }
                    println!("  min_tension  = {:.2} kN", st.min_tension / 1e3);
                    if let Some(b) = &buoyancy {
                        println!("  {}", b.describe());
                    }
                }
            }
        }
        Ok(())
    }
}
