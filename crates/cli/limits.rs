//! Resource limits on the command line: `--max-samples`, `--max-depth-limit`, `--max-memory`.
//!
//! The scene loader checks the file's own settings (errors point at the key); after flag
//! overrides and the crop, [`check_final`] checks what will actually run, naming the flags.

use crate::args::{LimitArgs, SettingsArgs};
use crate::failure::Failure;
use illum_render::RenderSettings;
use illum_scene::Limits;

/// The limits the flags ask for (defaults where silent).
pub fn from_args(a: &LimitArgs) -> Limits {
    let d = Limits::default();
    Limits {
        max_samples: a.max_samples.unwrap_or(d.max_samples),
        max_depth: a.max_depth_limit.unwrap_or(d.max_depth),
        max_memory: a.max_memory.unwrap_or(d.max_memory),
    }
}

/// The limits the loader applies to the scene file's own values: a value a flag will replace
/// (or a frame only part of which is rendered) is checked after the override instead.
pub fn for_loading(limits: &Limits, s: &SettingsArgs, cropped: bool) -> Limits {
    let mut l = *limits;
    if s.frame.width.is_some() || s.frame.height.is_some() || s.spp.is_some() || cropped {
        l.max_samples = u64::MAX;
        l.max_memory = u64::MAX;
    }
    if s.max_depth.is_some() {
        l.max_depth = u32::MAX;
    }
    l
}

/// Checks the settings that will run (after overrides and crop).
pub fn check_final(limits: &Limits, s: &RenderSettings, a: &SettingsArgs) -> Result<(), Failure> {
    let from_flags = |names: &[(&str, bool)]| {
        let used: Vec<&str> = names.iter().filter(|(_, u)| *u).map(|(n, _)| *n).collect();
        if used.is_empty() {
            String::new()
        } else {
            format!("{}: ", used.join(", "))
        }
    };
    limits.check_depth(s.max_depth).map_err(|e| {
        Failure::input(format!(
            "{}{}",
            from_flags(&[("--max-depth", a.max_depth.is_some())]),
            e.message
        ))
    })?;
    let w = s.window();
    let dims = [
        ("--width", a.frame.width.is_some()),
        ("--height", a.frame.height.is_some()),
    ];
    limits
        .check_samples(w.width(), w.height(), s.spp)
        .map_err(|e| {
            let mut names = dims.to_vec();
            names.push(("--spp", a.spp.is_some()));
            Failure::input(format!("{}{}", from_flags(&names), e.message))
        })?;
    limits
        .check_frame(w.area() as u64)
        .map_err(|e| Failure::input(format!("{}{}", from_flags(&dims), e.message)))?;
    Ok(())
}
