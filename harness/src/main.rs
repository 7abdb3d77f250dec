//! `hangoff`: predict stinger hang-off cable forces from ship motions.

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(name = "hangoff", version, about = "Stinger hang-off cable forces from ship motions")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    #[command(flatten)]
    Model(hangoff::cli::model::ModelCommand),
    #[command(flatten)]
    Pipeline(hangoff::cli::pipeline::PipelineCommand),
    #[command(flatten)]
    Fmi(hangoff::cli::fmi::FmiCommand),
    #[command(flatten)]
    Synth(hangoff::cli::synth::SynthCommand),
    #[command(flatten)]
    Package(hangoff::cli::package::PackageCommand),
    #[command(flatten)]
    Analyses(hangoff::cli::analyses::AnalysesCommand),
    /// Print the version.
    Version,
}

fn main() -> std::process::ExitCode {
    // Behave like other command-line tools when the reader of our output goes away
    // (`hangoff matrices ... | head`): end quietly instead of panicking on a broken pipe.
    // SAFETY: restoring the default disposition of SIGPIPE before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    // println! panics when standard output cannot be written (a full disk, `> /dev/full`):
    // that is an error of the run, said as one, not a panic with a backtrace hint.
    let default_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let message = info.payload().downcast_ref::<String>().map(String::as_str).or_else(|| info.payload().downcast_ref::<&str>().copied()).unwrap_or("");
        if let Some(why) = message.strip_prefix("failed printing to stdout: ") {
            use std::io::Write as _;
            let _ = writeln!(std::io::stderr(), "error: cannot write to standard output: {why}");
            std::process::exit(1);
        }
        default_hook(info);
    }));
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).init();
    let cli = Cli::parse();
    let result: anyhow::Result<()> = match cli.command {
        Command::Model(c) => c.run(),
        Command::Pipeline(c) => c.run(),
        Command::Fmi(c) => c.run(),
        Command::Synth(c) => c.run(),
        Command::Package(c) => c.run(),
        Command::Analyses(c) => c.run(),
        Command::Version => {
            println!("hangoff {}", env!("CARGO_PKG_VERSION"));
            Ok(())
        }
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", hangoff::cli::error_text(&e));
            std::process::ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use clap::CommandFactory;

    /// Every argument of every command says in `--help` what it takes: an engineer reading
    /// `hangoff uplift --help` should not have to guess what `--set` or `--seed` is.
    #[test]
    fn every_argument_of_every_command_has_help_text() {
        let mut cli = super::Cli::command();
        cli.build();
        let mut bare = Vec::new();
        let mut seen = 0;
        for sub in cli.get_subcommands() {
            for arg in sub.get_arguments() {
                if matches!(arg.get_id().as_str(), "help" | "version") {
                    continue;
                }
                seen += 1;
                if arg.get_help().is_none_or(|h| h.to_string().trim().is_empty()) {
                    let name = arg.get_long().map_or_else(|| format!("<{}>", arg.get_id()), |l| format!("--{l}"));
                    bare.push(format!("{} {name}", sub.get_name()));
                }
            }
        }
        // The walk reached the commands' arguments (not only the top level's).
        assert!(seen > 100, "only {seen} arguments found");
        assert!(bare.is_empty(), "arguments without help text: {}", bare.join(", "));
    }
}
