//! `pnvs synthesize` as a user runs it: from any folder (the networks are built in), on any 2:1
//! panorama size, at full resolution, and failing with a message that says where the room is.

use std::path::{Path, PathBuf};
use std::process::Command;

fn fixture() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/fixtures/real/bedroom_aligned.png")
}

/// A scratch folder without a `models/` in it.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pnvs-synthesize-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// `pnvs synthesize --image IMAGE --translation T -o x.png` plus `extra`, in `dir`.
fn synthesize(dir: &Path, image: &Path, t: &str, extra: &[&str]) -> std::process::Output {
    let image = image.to_str().unwrap();
    let mut args = vec!["synthesize", "--image", image, "--translation", t];
    args.extend(extra);
    pnvs(dir, &args)
}

fn pnvs(dir: &Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_pnvs"))
        .current_dir(dir)
        .env_remove("RUST_BACKTRACE")
        .env_remove("RUST_LIB_BACKTRACE")
        .args(args)
        .output()
        .unwrap()
}

fn succeeded(out: &std::process::Output) -> bool {
    if !out.status.success() {
        eprintln!("{}", String::from_utf8_lossy(&out.stderr));
    }
    out.status.success()
}

#[test]
fn any_two_to_one_size_from_any_folder_at_full_resolution() {
    let dir = scratch("sizes");
    // 1000×500 is not a multiple of the networks' 256×128.
    let room = dir.join("room.png");
    image::open(fixture())
        .unwrap()
        .resize_exact(1000, 500, image::imageops::FilterType::Triangle)
        .save(&room)
        .unwrap();
    assert!(succeeded(&synthesize(
        &dir,
        &room,
        "0,0.4,0",
        &["-o", "small.png"]
    )));
    let size = |name: &str| image::image_dimensions(dir.join(name)).unwrap();
    assert_eq!(size("small.png"), (256, 128));
    let out = synthesize(
        &dir,
        &room,
        "0,0.4,0",
        &["--full-resolution", "-o", "full.png"],
    );
    assert!(succeeded(&out));
    assert!(String::from_utf8_lossy(&out.stdout).contains("moved by (0, 0.4, 0) m (1000×500)"));
    assert_eq!(size("full.png"), (1000, 500));
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn a_move_out_of_the_room_fails_with_its_extent() {
    let dir = scratch("outside");
    for (t, said) in [("5,0,0", "(5, 0, 0) m"), ("1e308,0,0", "(1e308, 0, 0) m")] {
        let out = synthesize(&dir, &fixture(), t, &["-o", "x.png"]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{t}: exit 0");
        assert!(
            stderr.contains(&format!("a move by {said} leaves the room")),
            "{stderr}"
        );
        assert!(stderr.contains(" m, y from "), "{stderr}");
        assert!(
            !stderr.contains("DVec3") && !stderr.contains("Stack backtrace"),
            "{stderr}"
        );
        assert!(!dir.join("x.png").exists());
    }
    let wide = dir.join("wide.png");
    image::RgbImage::new(300, 100).save(&wide).unwrap();
    let out = synthesize(&dir, &wide, "0,0,0", &["-o", "x.png"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("300×100"));
    std::fs::remove_dir_all(dir).unwrap();
}
