//! `hangoff build-fmu`: package a vessel's FMU.

use std::path::PathBuf;

use crate::cli::VesselArgs;
use crate::package::{build_fmu, PackageOptions};

#[derive(clap::Subcommand)]
pub enum PackageCommand {
    /// Build the FMI 2.0 co-simulation FMU of a reeving file.
    ///
    /// Generates the model, builds the shared library with cargo (in target/fmu, which all
    /// vessels share, or $CARGO_TARGET_DIR/fmu when that is set) and zips
    /// modelDescription.xml, binaries/linux64/ and documentation/ into the .fmu. Needs the
    /// hangoff source workspace and cargo.
    BuildFmu {
        #[command(flatten)]
        vessel: VesselArgs,
        /// The .fmu to write.
        #[arg(long = "output", short = 'o', value_name = "FILE.fmu")]
        output: PathBuf,
        /// The hangoff workspace to build from [default: $HANGOFF_WORKSPACE, else the one
        /// this program was built from].
        #[arg(long, value_name = "DIR")]
        workspace: Option<PathBuf>,
        /// Show cargo's progress.
        #[arg(long, short = 'v')]
        verbose: bool,
    },
}

impl PackageCommand {
    pub fn run(self) -> anyhow::Result<()> {
        match self {
            PackageCommand::BuildFmu {
                vessel: VesselArgs { reeving, set },
                output,
                workspace,
                verbose,
            } => {
                crate::output::check_outputs(&[("FMU (-o)", Some(&output))], &[("reeving file", Some(&reeving))])?;
                // A file that cannot be built is said before the note that a build starts.
                crate::analyses::ModelSetup::load(&reeving, set.as_deref())?;
                if !verbose {
                    eprintln!("building the FMU of {} with cargo (a first build takes a few minutes; -v shows progress)", reeving.display());
                }
                let built = build_fmu(&PackageOptions {
                    reeving,
                    set,
                    output,
                    workspace,
                    verbose,
                })?;
                println!(
                    "{} ({}, GUID {})",
                    built.path.display(),
                    built.model_identifier,
                    built.guid
                );
                Ok(())
            }
        }
    }
}
