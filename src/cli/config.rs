//! `sparge-pipe config defaults [--config FILE] [--set KEY=VALUE]`: prints the fully
//! resolved configuration (every default filled in, as a stage would run it), each
//! key under its meaning, unit and default from the schema's doc comments
//! (`config::annotate`). The output is itself a valid configuration file.

use super::ConfigArgs;

/// Arguments of `config`.
#[derive(Debug, clap::Args)]
pub struct ConfigCmdArgs {
    #[command(subcommand)]
    command: ConfigCommand,
}

#[derive(Debug, clap::Subcommand)]
enum ConfigCommand {
    /// Print the resolved configuration (the defaults, or FILE with --set applied),
    /// every key with its meaning, unit and default.
    Defaults(ConfigArgs),
}

/// Runs `config`.
pub fn run(args: ConfigCmdArgs) -> anyhow::Result<()> {
    match args.command {
        ConfigCommand::Defaults(c) => {
            let config = c.load()?;
            let (text, _) = sparge_pipe::config::annotate(&sparge_pipe::config::to_yaml(&config));
            print!("{text}");
            Ok(())
        }
    }
}
