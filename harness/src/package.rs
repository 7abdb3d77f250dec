//! Packaging a vessel's FMU: reeving file -> `<model_identifier>.fmu`.
//!
//! 1. The generator renders the vessel's modelDescription.xml and equations (the same call,
//!    with the same inputs, that the FMU's `build.rs` makes, so the XML is identical to the
//!    one compiled in; the GUID is checked in the built binary).
//! 2. `cargo build --release -p hangoff-fmu` builds the shared library with
//!    `HANGOFF_REEVING`/`HANGOFF_SET` set, in `<workspace>/target/fmu` (or
//!    `$CARGO_TARGET_DIR/fmu` when that is set, as for the user's own builds). Every vessel shares
//!    that one target directory, so the dependencies are compiled once and switching
//!    vessels recompiles only the `hangoff-fmu` crate. A lock file held from the build until
//!    the library has been read keeps concurrent packagings (several test processes, two
//!    users) from shipping each other's library; the GUID check below would catch it.
//! 3. The archive gets `modelDescription.xml`, `binaries/linux64/<model_identifier>.so` and
//!    `documentation/` (index.html, the equations of motion, the model's assumptions and
//!    the reeving file itself). It is written to a temporary file beside the target and
//!    renamed into place, so a failed build never leaves a half-written .fmu.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{bail, Context, Result};

/// What to build.
#[derive(Debug, Clone)]
pub struct PackageOptions {
    /// The reeving file.
    pub reeving: PathBuf,
    /// A parameter set of the file (`None`: the file's own values).
    pub set: Option<String>,
    /// The .fmu to write.
    pub output: PathBuf,
    /// The workspace holding the `fmu/` crate (default: [`default_workspace`]).
    pub workspace: Option<PathBuf>,
    /// Let cargo print its progress (on stderr).
    pub verbose: bool,
}

/// What was built.
#[derive(Debug, Clone)]
pub struct PackagedFmu {
    pub path: PathBuf,
    pub model_identifier: String,
    pub guid: String,
}

/// The workspace this program was built from (its `fmu/` crate builds the FMUs), unless
/// `HANGOFF_WORKSPACE` names another.
/// Where FMUs are built: `fmu` under `$CARGO_TARGET_DIR` when the user has set it (to keep
/// builds out of the source tree), else under the workspace's `target`.
fn fmu_target_dir(workspace: &Path) -> PathBuf {
    fmu_target_dir_for(workspace, std::env::var_os("CARGO_TARGET_DIR"))
}

/// [`fmu_target_dir`] for a given value of `CARGO_TARGET_DIR`.
fn fmu_target_dir_for(workspace: &Path, cargo_target_dir: Option<std::ffi::OsString>) -> PathBuf {
    match cargo_target_dir.filter(|d| !d.is_empty()) {
        Some(dir) => {
            let dir = PathBuf::from(dir);
            // A relative CARGO_TARGET_DIR is relative to where cargo runs: the workspace.
            if dir.is_absolute() { dir } else { workspace.join(dir) }.join("fmu")
        }
        None => workspace.join("target").join("fmu"),
    }
}

pub fn default_workspace() -> PathBuf {
    if let Some(w) = std::env::var_os("HANGOFF_WORKSPACE").filter(|w| !w.is_empty()) {
        return PathBuf::from(w);
    }
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("harness/ sits in the workspace")
        .to_path_buf()
}

/// The FMI 2.0 platform folder of this machine, or an error where no FMU can be built.
fn platform() -> Result<(&'static str, &'static str)> {
    if cfg!(all(target_os = "linux", target_pointer_width = "64")) {
        Ok(("linux64", "so"))
    } else {
        bail!("building FMUs is supported on 64-bit Linux only (binaries/linux64)")
    }
}

/// The model's assumptions, for `documentation/assumptions.txt`.
const ASSUMPTIONS: &str = "\
Model assumptions (docs/model.md of the hangoff project)

- Planar (x, z) model in the ship frame: origin at the ship's centre of gravity, x forward,
  z up; pitch positive bow down (right-handed about +y).
- The ship is rigid; its motion at the CoG is the input: surge [m], heave [m], pitch [rad],
  their velocities and accelerations. The hinge, top sheaves, dead ends (load cells) and
  winches are ship-fixed; winches are rigid.
- The stinger is one rigid body hinged to the ship; its sections are rigidly connected.
- Generalised coordinates: phi (stinger rotation, absolute, same sense as pitch) and one
  rotation alpha per sheave relative to its block.
- Rope segments are linear springs between consecutive path elements (T = k du); the
  reference configuration is unstretched; static tension comes from the static
  equilibrium under gravity. The equations are linearised about the reference
  configuration (first-order kinematics), keeping the gravity pendulum term.
- Damping: the chosen `damping_model` (none, viscous per DOF, modal fractions, Rayleigh, or
  rope internal damping), see equations.txt.
- Static buoyancy of the submerged parts (water_level, water_density and the displaced
  volumes of the reeving file) is part of the static forcing; none when the stinger is
  out of the water.
- Slack ropes (parameter slack) and Coulomb bearing friction with sticking (parameter
  friction, friction_coefficient, bore_diameter) are options, off by default; with both
  off the model is the linear one above. See docs/hybrid.md of the hangoff project.

FMU behaviour

- fmi2ExitInitializationMode puts the state at the static equilibrium for the inputs set
  at the start time (velocities zero), so constant inputs keep it at rest.
- Inputs are linear over each communication step (value from fmi2SetReal, slope from
  fmi2SetRealInputDerivatives, order 1); the integration is exact for such inputs. A value
  set without a slope is held over the step; an input not set at a communication point
  continues along its last line.
- integrator: 0 automatic (modal for classical damping, direct otherwise), 1 direct
  (matrix exponential of the state equations), 2 modal (per-mode exact solution).
- Outputs: load_cell_<cable> (tension of the segment at each load-cell dead end, N,
  positive in tension), total_force (sum of parts x load-cell tension, as the logger
  reports it), phi [rad], min_tension (smallest segment tension, N), peak_tension (largest
  segment tension since the previous communication point, N), slack_segments (how many
  segments are slack), any_slack (any segment slack).
";

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Build the FMU described by `opts`.
pub fn build_fmu(opts: &PackageOptions) -> Result<PackagedFmu> {
    let (platform, ext) = platform()?;
    let workspace = opts.workspace.clone().unwrap_or_else(default_workspace);
    let manifest = workspace.join("Cargo.toml");
    if !workspace.join("fmu").join("Cargo.toml").is_file() {
        bail!(
            "{} holds no fmu/ crate to build the FMU from (set HANGOFF_WORKSPACE or --workspace)",
            workspace.display()
        );
    }
    let reeving = std::fs::canonicalize(&opts.reeving)
        .with_context(|| format!("reeving file {}", opts.reeving.display()))?;
    let reeving_text =
        std::fs::read(&reeving).with_context(|| format!("reading {}", reeving.display()))?;
    // Before the (long) build: a geometry whose static equilibrium the linear model cannot
    // describe is refused, as every other command refuses it, and so is a .fmu that could
    // not be written where asked (a file in the way of its folder, a folder that takes no
    // files), which was found out only after minutes of compiling.
    crate::analyses::ModelSetup::load(&opts.reeving, opts.set.as_deref())?;
    crate::output::check_creatable(&opts.output)?;

    // 1. What the build will compile in.
    let staging = crate::interrupt::TempDir::new().context("creating a staging directory")?;
    let sources =
        hangoff_generator::generate_fmu_sources(&reeving, opts.set.as_deref(), staging.path())
            .with_context(|| format!("generating the model of {}", reeving.display()))?;
    let id = sources.model_identifier.clone();

    // 2. The shared library, in the target directory all vessels share (see the module
    // docs), locked until the library has been read into memory.
    let target_dir = fmu_target_dir(&workspace);
    std::fs::create_dir_all(&target_dir)
        .with_context(|| format!("creating {}", target_dir.display()))?;
    let lock_path = target_dir.join(".hangoff-package.lock");
    let build_lock = std::fs::File::create(&lock_path)
        .with_context(|| format!("creating the lock file {}", lock_path.display()))?;
    build_lock
        .lock()
        .with_context(|| format!("locking {}", lock_path.display()))?;
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut cmd = Command::new(&cargo);
    cmd.args([
        "build",
        "--release",
        "-p",
        "hangoff-fmu",
        "--lib",
        "--manifest-path",
    ])
    .arg(&manifest)
    .env("CARGO_TARGET_DIR", &target_dir)
    .env("HANGOFF_REEVING", &reeving);
    match &opts.set {
        Some(s) => cmd.env("HANGOFF_SET", s),
        None => cmd.env_remove("HANGOFF_SET"),
    };
    if !opts.verbose {
        cmd.arg("--quiet");
    }
    // Cargo's progress and errors go to our stderr; our stdout stays for the result.
    cmd.stdout(std::process::Stdio::inherit())
        .stderr(std::process::Stdio::inherit());
    // A process group of its own, stopped with the program if that is interrupted, with
    // the rustc processes it runs (a `kill` of hangoff alone does not reach them, and a
    // signal to cargo alone does not reach rustc).
    {
        use std::os::unix::process::CommandExt;
        cmd.process_group(0);
    }
    let mut child = cmd
        .spawn()
        .with_context(|| format!("running {}", Path::new(&cargo).display()))?;
    let running = crate::interrupt::register_child_group(child.id());
    let status = child
        .wait()
        .with_context(|| format!("running {}", Path::new(&cargo).display()))?;
    drop(running);
    if !status.success() {
        bail!(
            "cargo build of the FMU for {} failed ({status})",
            reeving.display()
        );
    }
    let binary = target_dir
        .join("release")
        .join(format!("libhangoff_fmu.{ext}"));
    let lib = std::fs::read(&binary)
        .with_context(|| format!("reading the built library {}", binary.display()))?;
    if !lib
        .windows(sources.guid.len())
        .any(|w| w == sources.guid.as_bytes())
    {
        // The FMU crate generates its model with the workspace's own generator, whose GUID
        // holds a fingerprint of the workspace's FMU code (generator/build.rs): a workspace
        // edited since this program was built gives another GUID than this program's.
        bail!(
            "the library {} was not built for GUID {}: the workspace {} holds other FMU code than this hangoff was built from (the GUID includes the code's fingerprint; rebuild hangoff from that workspace), or the build is stale (remove {} and retry)",
            binary.display(),
            sources.guid,
            workspace.display(),
            target_dir.display()
        );
    }

    drop(build_lock);

    // 3. The archive, atomically.
    let out_dir = crate::output::folder_of(&opts.output);
    // Both errors are said of the .fmu asked for: the io messages alone name a temporary file
    // or say "File exists" of a folder that a file is in the way of.
    let cannot = |e: std::io::Error| anyhow::anyhow!("{}: cannot be written: {}", opts.output.display(), crate::output::why_not_writable(&out_dir, &e));
    std::fs::create_dir_all(&out_dir).map_err(cannot)?;
    // Staged as every result file is: beside its target, with the user's usual permissions
    // (0644 with a umask of 022, not a temporary file's 0600), flushed and renamed into
    // place, removed if the program is interrupted.
    let mut staged = crate::output::Staged::new();
    let tmp = staged.path_for(&opts.output)?;
    {
        let file = std::fs::File::create(&tmp).with_context(|| format!("writing {}", opts.output.display()))?;
        let mut zip = zip::ZipWriter::new(file);
        let deflated = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated);
        let mut add = |name: &str, bytes: &[u8]| -> Result<()> {
            zip.start_file(name, deflated)
                .with_context(|| format!("adding {name}"))?;
            zip.write_all(bytes)
                .with_context(|| format!("writing {name}"))?;
            Ok(())
        };
        add("modelDescription.xml", sources.model_description.as_bytes())?;
        add(&format!("binaries/{platform}/{id}.{ext}"), &lib)?;
        let reeving_name = reeving
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "reeving.toml".into());
        let set_note = opts
            .set
            .as_deref()
            .map(|s| format!(", parameter set <code>{}</code>", html_escape(s)))
            .unwrap_or_default();
        let index = format!(
            "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{id}</title></head><body>\n\
             <h1>{id}</h1>\n<p>FMI 2.0 co-simulation FMU of a stinger hang-off system, generated by hangoff {} from \
             <code>{}</code>{set_note} (GUID <code>{}</code>).</p>\n<ul>\n\
             <li><a href=\"equations.txt\">equations.txt</a>: the equations of motion, outputs and parameters</li>\n\
             <li><a href=\"assumptions.txt\">assumptions.txt</a>: what the model assumes and how the FMU behaves</li>\n\
             <li><a href=\"{reeving_name}\">{reeving_name}</a>: the reeving file</li>\n</ul>\n</body></html>\n",
            env!("CARGO_PKG_VERSION"),
            html_escape(&reeving_name),
            sources.guid
        );
        add("documentation/index.html", index.as_bytes())?;
        add("documentation/equations.txt", sources.equations.as_bytes())?;
        add("documentation/assumptions.txt", ASSUMPTIONS.as_bytes())?;
        add(&format!("documentation/{reeving_name}"), &reeving_text)?;
        zip.finish().context("finishing the archive")?;
    }
    staged.commit()?;
    Ok(PackagedFmu {
        path: opts.output.clone(),
        model_identifier: id,
        guid: sources.guid,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fmus_are_built_under_the_users_cargo_target_dir_when_set() {
        let ws = Path::new("/src/hangoff");
        assert_eq!(fmu_target_dir_for(ws, None), PathBuf::from("/src/hangoff/target/fmu"));
        assert_eq!(fmu_target_dir_for(ws, Some("".into())), PathBuf::from("/src/hangoff/target/fmu"), "an empty value is unset");
        assert_eq!(fmu_target_dir_for(ws, Some("/tmp/build".into())), PathBuf::from("/tmp/build/fmu"));
        assert_eq!(fmu_target_dir_for(ws, Some("out".into())), PathBuf::from("/src/hangoff/out/fmu"), "relative to the workspace, where cargo runs");
    }
}
