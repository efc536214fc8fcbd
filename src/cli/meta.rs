//! What the command line says about itself: `--version` (with the commit
//! the binary was built from, see `build.rs`), `cgrail completions SHELL`
//! (clap_complete) and `cgrail man` (clap_mangen), all generated from the
//! same clap definitions as the parser: [`super::main`] hands them the
//! parser's [`clap::Command`].

use std::process::ExitCode;

/// `cgrail --version`: the crate version and the commit, e.g.
/// `0.1.0 (commit 1a2b3c4d5e6f)`, `0.1.0 (commit 1a2b3c4d5e6f-dirty)` when the
/// tree had changes, or `0.1.0 (built outside git)`.
pub const VERSION: &str = concat!(
    env!("CARGO_PKG_VERSION"),
    " (",
    env!("CGRAIL_BUILD_COMMIT"),
    ")"
);

/// The shells `cgrail completions` writes for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Shell {
    /// Bash (bash-completion).
    Bash,
    /// Zsh (a `_cgrail` file on `$fpath`).
    Zsh,
    /// Fish.
    Fish,
    /// PowerShell.
    Powershell,
}

/// Arguments of `cgrail completions`.
#[derive(Debug, clap::Args)]
pub struct CompletionsArgs {
    /// The shell to complete for.
    #[arg(value_enum, value_name = "SHELL")]
    pub shell: Shell,
}

/// Run `cgrail completions SHELL` for the command line `cmd`.
pub fn completions(args: CompletionsArgs, mut cmd: clap::Command) -> anyhow::Result<ExitCode> {
    let shell = match args.shell {
        Shell::Bash => clap_complete::Shell::Bash,
        Shell::Zsh => clap_complete::Shell::Zsh,
        Shell::Fish => clap_complete::Shell::Fish,
        Shell::Powershell => clap_complete::Shell::PowerShell,
    };
    clap_complete::generate(shell, &mut cmd, "cgrail", &mut std::io::stdout());
    Ok(ExitCode::SUCCESS)
}

/// Arguments of `cgrail man`.
#[derive(Debug, clap::Args)]
pub struct ManArgs {
    /// A subcommand whose page to print (`cgrail-SUBCOMMAND(1)`) instead of cgrail's.
    #[arg(value_name = "SUBCOMMAND")]
    pub command: Option<String>,
}

/// Run `cgrail man [SUBCOMMAND]`: the manual page of the command line
/// `cmd` (its options and the list of subcommands), or of one subcommand.
pub fn man(args: ManArgs, cmd: clap::Command) -> anyhow::Result<ExitCode> {
    let mut cmd = cmd.disable_help_subcommand(true);
    cmd.build();
    let page = match &args.command {
        None => cmd,
        Some(name) => {
            let names: Vec<String> = cmd
                .get_subcommands()
                .map(|c| c.get_name().to_string())
                .collect();
            let sub = cmd.find_subcommand(name).cloned().ok_or_else(|| {
                anyhow::anyhow!(
                    "no subcommand '{name}': give one of {}, or none for cgrail's own page",
                    names.join(", ")
                )
            })?;
            sub.version(VERSION)
        }
    };
    let mut out = Vec::new();
    clap_mangen::Man::new(page)
        .render(&mut out)
        .map_err(|e| anyhow::anyhow!("cannot write the manual page: {e}"))?;
    use std::io::Write;
    std::io::stdout()
        .write_all(&out)
        .map_err(|e| anyhow::anyhow!("cannot write the manual page to stdout: {e}"))?;
    Ok(ExitCode::SUCCESS)
}
