//! Write a scene with every key at its default, commented (a scene needs only `mesh` and
//! what differs from these). To stdout, or to a file with -o.

use super::prelude::*;

/// `dermis init`'s arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Scene file to write (refused if it exists, unless --force).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Overwrite an existing file.
    #[arg(long)]
    pub force: bool,
}

/// Runs the command.
pub fn run(args: Args) -> Result<()> {
    let Args { output, force } = args;
    let text = dermis::scene::format::keys::template();
    match output {
        None => print!("{text}"),
        Some(p) => {
            let io = |e| dermis::Error::Io { path: p.clone(), source: e };
            let mut f = std::fs::OpenOptions::new();
            f.write(true);
            if force {
                f.create(true).truncate(true);
            } else {
                f.create_new(true);
            }
            std::io::Write::write_all(&mut f.open(&p).map_err(io)?, text.as_bytes()).map_err(io)?;
            println!("wrote {}", p.display());
        }
    }
    Ok(())
}
