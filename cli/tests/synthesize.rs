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

fn pnvs(dir: &Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_pnvs"))
        .current_dir(dir)
        .env_remove("RUST_BACKTRACE")
        .env_remove("RUST_LIB_BACKTRACE")
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn any_two_to_one_size_from_any_folder_at_full_resolution() {
    let dir = scratch("sizes");
    // 1000×500 is not a multiple of the networks' 256×128.
    let image = image::open(fixture()).unwrap().resize_exact(
        1000,
        500,
        image::imageops::FilterType::Triangle,
    );
    image.save(dir.join("room.png")).unwrap();
    let out = pnvs(
        &dir,
        &[
            "synthesize",
            "--image",
            "room.png",
            "--translation",
            "0,0.4,0",
            "-o",
            "small.png",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        image::image_dimensions(dir.join("small.png")).unwrap(),
        (256, 128)
    );
    let out = pnvs(
        &dir,
        &[
            "synthesize",
            "--image",
            "room.png",
            "--translation",
            "0,0.4,0",
            "--full-resolution",
            "-o",
            "full.png",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("moved by (0, 0.4, 0) m (1000×500)"));
    assert_eq!(
        image::image_dimensions(dir.join("full.png")).unwrap(),
        (1000, 500)
    );
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn a_move_out_of_the_room_fails_with_its_extent() {
    let dir = scratch("outside");
    let image = fixture();
    for t in ["5,0,0", "1e308,0,0"] {
        let out = pnvs(
            &dir,
            &[
                "synthesize",
                "--image",
                image.to_str().unwrap(),
                "--translation",
                t,
                "-o",
                "x.png",
            ],
        );
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{t}: exit 0");
        assert!(stderr.contains("leaves the room"), "{stderr}");
        assert!(stderr.contains(" m, y from "), "{stderr}");
        assert!(!stderr.contains("DVec3"), "{stderr}");
        assert!(!dir.join("x.png").exists());
    }
    let out = pnvs(
        &dir,
        &[
            "synthesize",
            "--image",
            image.to_str().unwrap(),
            "--translation",
            "5,0,0",
            "-o",
            "x.png",
        ],
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("a move by (5, 0, 0) m leaves the room"));
    let wide = dir.join("wide.png");
    image::RgbImage::new(300, 100).save(&wide).unwrap();
    let out = pnvs(
        &dir,
        &[
            "synthesize",
            "--image",
            wide.to_str().unwrap(),
            "--translation",
            "0,0,0",
            "-o",
            "x.png",
        ],
    );
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("300×100"));
    std::fs::remove_dir_all(dir).unwrap();
}
