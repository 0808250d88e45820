//! Link options for the `mogt` binary only. They cut its process start-up, which dominates a
//! whole-process `mogt solve` on small models (issue 2's 300x-over-pymdptoolbox benchmark): on
//! linux-gnu the binary is linked statically (glibc and the unwinder from their `.a` archives) as
//! a position-dependent executable, so the kernel maps one file and nothing is relocated or
//! resolved before `main`. Each step is probed and skipped where the toolchain cannot do it; see
//! docs/mdp.md, "Start-up of the binary". `MOGT_PLAIN_LINK=1` turns it all off.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The C libraries rustc names for a dynamically linked std on linux-gnu.
const LIBS: [&str; 6] = ["c", "m", "util", "rt", "pthread", "dl"];

fn main() {
    println!("cargo::rerun-if-changed=build.rs");
    println!("cargo::rerun-if-env-changed=MOGT_PLAIN_LINK");
    println!("cargo::rerun-if-env-changed=CC");
    let var = |k: &str| std::env::var(k).unwrap_or_default();
    let out = PathBuf::from(var("OUT_DIR"));
    let mode = if var("MOGT_PLAIN_LINK") == "1"
        || var("CARGO_CFG_TARGET_OS") != "linux"
        || var("CARGO_CFG_TARGET_ENV") != "gnu"
    {
        "plain"
    } else if let Some(dir) = static_redirects(&out) {
        // rustc asks for `-Bdynamic -lgcc_s -lutil ... -lc`; the scripts in `dir`, found before
        // the system's shared objects, turn each into its static archive (libgcc_s becomes
        // libgcc_eh, as `-C target-feature=+crt-static` does). That flag itself cannot be set for
        // one binary: it would also apply to proc-macros and to the Python cdylib.
        println!("cargo::rustc-link-arg-bin=mogt=-static");
        println!("cargo::rustc-link-arg-bin=mogt=-no-pie");
        println!("cargo::rustc-link-arg-bin=mogt=-L{}", dir.display());
        "static"
    } else {
        // Still position-dependent (no relative relocations to apply: 8,354 in the PIE build)
        // and lazily bound: rustc's `-z relro -z now` would bind every libc import before main.
        println!("cargo::rustc-link-arg-bin=mogt=-no-pie");
        println!("cargo::rustc-link-arg-bin=mogt=-Wl,-z,lazy,-z,norelro");
        "dynamic"
    };
    println!("cargo::rustc-env=MOGT_LINK_MODE={mode}");
}

/// Writes `libX.so` linker scripts that name the static archives of [`LIBS`] (and libgcc_eh for
/// libgcc_s) into `OUT_DIR/static-libs`, then links a C probe with them; returns the folder when
/// every archive exists and the probe links and runs.
fn static_redirects(out: &Path) -> Option<PathBuf> {
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let archive = |name: &str| -> Option<PathBuf> {
        let o = Command::new(&cc)
            .arg(format!("-print-file-name={name}"))
            .output()
            .ok()?;
        let p = PathBuf::from(String::from_utf8(o.stdout).ok()?.trim());
        (p.is_absolute() && p.exists()).then_some(p)
    };
    let gcc = archive("libgcc.a")?;
    let gcc_eh = archive("libgcc_eh.a")?;
    let dir = out.join("static-libs");
    std::fs::create_dir_all(&dir).ok()?;
    for lib in LIBS {
        let a = archive(&format!("lib{lib}.a"))?;
        let script = if lib == "c" {
            format!(
                "GROUP({} {} {})\n",
                a.display(),
                gcc.display(),
                gcc_eh.display()
            )
        } else {
            format!("INPUT({})\n", a.display())
        };
        std::fs::write(dir.join(format!("lib{lib}.so")), script).ok()?;
    }
    std::fs::write(
        dir.join("libgcc_s.so"),
        format!("INPUT({})\n", gcc_eh.display()),
    )
    .ok()?;
    // The probe links the way rustc will: dynamic search order, our folder first.
    let src = out.join("probe.c");
    let exe = out.join("probe");
    std::fs::write(
        &src,
        "#include <stdio.h>\nint main(void){puts(\"ok\");return 0;}\n",
    )
    .ok()?;
    let mut link = Command::new(&cc);
    link.args(["-static", "-no-pie", "-nodefaultlibs"])
        .arg(format!("-L{}", dir.display()))
        .arg(&src)
        .args([
            "-Wl,-Bdynamic",
            "-lgcc_s",
            "-lutil",
            "-lrt",
            "-lpthread",
            "-lm",
            "-ldl",
            "-lc",
        ])
        .arg("-o")
        .arg(&exe);
    if !link.status().ok()?.success() {
        return None;
    }
    let ran = Command::new(&exe).output().ok()?;
    (ran.status.success() && ran.stdout == b"ok\n").then_some(dir)
}
