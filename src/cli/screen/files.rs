//! The files a screening checks: paths as given, folders searched, glob patterns expanded.

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use hexguard::Error;

/// Extensions a folder's trajectory files have (case-insensitive); a file named on the
/// command line is taken whatever its name.
const EXTENSIONS: [&str; 4] = ["csv", "tsv", "txt", "json"];

/// A file to check, and the name its row shows.
#[derive(Debug, Clone)]
pub struct Found {
    pub shown: String,
    pub path: PathBuf,
    /// Its path under the folder it was found in (its file name when named itself): a
    /// name for files written about it, the same wherever the library lies.
    pub name: String,
}

/// A path that named nothing to check, with why.
pub struct Missing {
    pub shown: String,
    pub error: Error,
}

/// Every file `args` name, each once and in the order named (a folder's in name order),
/// leaving out `skip` (the manifest) and hidden files and folders under a folder.
pub fn collect(args: &[String], skip: Option<&Path>) -> (Vec<Found>, Vec<Missing>) {
    let skip = skip.and_then(|p| p.canonicalize().ok());
    let mut seen = HashSet::new();
    let (mut found, mut missing) = (Vec::new(), Vec::new());
    let mut take = |path: PathBuf, under: &Path, found: &mut Vec<Found>| {
        let real = path.canonicalize().unwrap_or_else(|_| path.clone());
        if Some(&real) != skip.as_ref() && seen.insert(real) {
            let name = match path.strip_prefix(under) {
                Ok(rel) if !under.as_os_str().is_empty() => rel.display().to_string(),
                _ => path.file_name().map_or_else(
                    || path.display().to_string(),
                    |n| n.to_string_lossy().into_owned(),
                ),
            };
            found.push(Found {
                shown: path.display().to_string(),
                path,
                name,
            });
        }
    };
    for arg in args {
        let path = PathBuf::from(arg);
        let (before, folder) = (found.len(), path.is_dir());
        if folder {
            walk(&path, &mut |p| take(p, &path, &mut found), &mut missing);
        } else if path.exists() {
            take(path, Path::new(""), &mut found);
        } else if arg.contains(['*', '?', '[']) {
            let (mut unlisted, mut unread) = (Vec::new(), Vec::new());
            let each = &mut |p: PathBuf| {
                if p.is_dir() {
                    walk(&p, &mut |q| take(q, &p, &mut found), &mut unlisted);
                } else {
                    take(p, Path::new(""), &mut found);
                }
            };
            let expanded = expand(arg, each, &mut unread);
            missing.append(&mut unread);
            missing.append(&mut unlisted);
            if let Err(error) = expanded {
                missing.push(Missing {
                    shown: arg.clone(),
                    error,
                });
            }
        } else {
            missing.push(Missing {
                shown: arg.clone(),
                error: Error::invalid(arg.clone(), "no such file or folder"),
            });
        }
        if found.len() == before && folder {
            missing.push(Missing {
                shown: arg.clone(),
                error: Error::invalid(
                    arg.clone(),
                    format!(
                        "the folder holds no trajectory file (.{})",
                        EXTENSIONS.join(", .")
                    ),
                ),
            });
        }
    }
    (found, missing)
}

/// A glob pattern's matches, in name order; a pattern that matches nothing is an error.
fn expand(
    pattern: &str,
    each: &mut dyn FnMut(PathBuf),
    missing: &mut Vec<Missing>,
) -> Result<(), Error> {
    let paths = glob::glob(pattern)
        .map_err(|e| Error::invalid(pattern.to_string(), format!("not a glob pattern: {e}")))?;
    let mut any = false;
    for p in paths {
        any = true;
        match p {
            Ok(p) => each(p),
            Err(e) => {
                let shown = e.path().display().to_string();
                missing.push(Missing {
                    error: Error::invalid(shown.clone(), format!("cannot list: {}", e.error())),
                    shown,
                });
            }
        }
    }
    if any {
        Ok(())
    } else {
        Err(Error::invalid(pattern.to_string(), "matches no file"))
    }
}

/// The trajectory files under `dir`, in name order, hidden entries left out; a folder or
/// file that cannot be listed is named in `missing`, never skipped in silence.
fn walk(dir: &Path, each: &mut dyn FnMut(PathBuf), missing: &mut Vec<Missing>) {
    let entries = walkdir::WalkDir::new(dir)
        .sort_by_file_name()
        .into_iter()
        .filter_entry(|e| e.depth() == 0 || !e.file_name().to_string_lossy().starts_with('.'));
    for e in entries {
        match e {
            Ok(e) if e.file_type().is_file() && is_trajectory(e.path()) => each(e.into_path()),
            Ok(_) => {}
            Err(e) => {
                let shown = e.path().unwrap_or(dir).display().to_string();
                missing.push(Missing {
                    error: Error::invalid(shown.clone(), format!("cannot list: {e}")),
                    shown,
                });
            }
        }
    }
}

fn is_trajectory(path: &Path) -> bool {
    path.extension()
        .and_then(|x| x.to_str())
        .is_some_and(|x| EXTENSIONS.iter().any(|e| x.eq_ignore_ascii_case(e)))
}
