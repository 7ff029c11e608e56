//! `pnvs synthesize` as a user runs it: from any folder (the networks are built in), on any 2:1
//! panorama size, at full resolution, and failing with a message that says where the room is.

use std::path::{Path, PathBuf};
use std::process::Command;

fn fixture() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/fixtures/bedroom.png")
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

/// The file names in `dir`, sorted.
fn names_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// `pnvs synthesize --image in` with the two translations of the shard checks, into `out`, plus
/// `extra`.
fn two_views(dir: &Path, out: &str, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "synthesize",
        "--image",
        "in",
        "--translation",
        "0,0.2,0",
        "--translation",
        "0.1,0,0",
        "-o",
        out,
    ];
    args.extend(extra);
    pnvs(dir, &args)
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

#[test]
fn a_batch_writes_every_view_resumes_skips_bad_files_and_shards() {
    let dir = scratch("batch");
    let input = dir.join("in");
    std::fs::create_dir_all(&input).unwrap();
    let small = |name: &str| {
        image::open(fixture())
            .unwrap()
            .resize_exact(512, 256, image::imageops::FilterType::Triangle)
            .save(input.join(name))
            .unwrap();
    };
    small("a.png");
    small("b.jpg");
    std::fs::write(input.join("broken.png"), b"not a png").unwrap();
    std::fs::write(input.join("notes.txt"), b"not a panorama").unwrap();
    let batch = |extra: &[&str]| {
        let mut args = vec![
            "synthesize",
            "--image",
            "in",
            "--translation",
            "0.3,0,0",
            "--translation",
            "-0.2,0.1,0",
            "--translation",
            "9,0,0",
            "-o",
            "out",
        ];
        args.extend(extra);
        pnvs(&dir, &args)
    };
    let out = batch(&["--threads", "2"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    // The broken file and the move out of the room fail, are named, and the run exits non-zero
    // after writing the rest.
    assert!(!out.status.success());
    assert!(stderr.contains("broken.png"), "{stderr}");
    assert!(stderr.contains("moved by (9, 0, 0) m"), "{stderr}");
    assert!(stderr.contains("3 failures"), "{stderr}");
    let names = [
        "a_x0.30_y0.00_z0.00.png",
        "a_x-0.20_y0.10_z0.00.png",
        "b_x0.30_y0.00_z0.00.png",
        "b_x-0.20_y0.10_z0.00.png",
    ];
    let out_dir = dir.join("out");
    for name in names {
        assert_eq!(
            image::image_dimensions(out_dir.join(name)).unwrap(),
            (256, 128),
            "{name}"
        );
    }
    let listed = names_in(&out_dir);
    assert_eq!(
        listed.len(),
        4,
        "only complete views, no temporary files: {listed:?}"
    );

    // A rerun skips what exists (a removed view is written again).
    std::fs::remove_file(out_dir.join(names[3])).unwrap();
    let before = std::fs::metadata(out_dir.join(names[0]))
        .unwrap()
        .modified()
        .unwrap();
    let out = batch(&[]);
    assert!(
        String::from_utf8_lossy(&out.stdout).contains("wrote 1 views"),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("3 already there"));
    assert_eq!(
        std::fs::metadata(out_dir.join(names[0]))
            .unwrap()
            .modified()
            .unwrap(),
        before
    );
    assert!(out_dir.join(names[3]).is_file());

    // --strict stops at the first failure; shards split the panoramas (a, b, broken in name
    // order: shard 2/3 is b alone).
    let out = two_views(&dir, "shard", &["--shard", "2/3"]);
    assert!(succeeded(&out));
    assert_eq!(
        names_in(&dir.join("shard")),
        ["b_x0.00_y0.20_z0.00.png", "b_x0.10_y0.00_z0.00.png"]
    );
    let out = two_views(&dir, "strict", &["--shard", "3/3", "--strict"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("broken.png"));
    let out = pnvs(
        &dir,
        &[
            "synthesize",
            "--image",
            "in",
            "--translation",
            "0,0,0",
            "-o",
            "x",
            "--shard",
            "4/3",
        ],
    );
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("1 ≤ K ≤ M"));
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn a_given_depth_map_replaces_the_estimate() {
    let dir = scratch("depth");
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/pnvs/hard");
    let image = data.join("source_image/scene_00000_809176.png");
    let depth = data.join("source_depth/scene_00000_809176.png");
    let run = |extra: &[&str], out: &str| {
        let mut args = vec!["--full-resolution", "-o", out];
        args.extend(extra);
        synthesize(&dir, &image, "0,0.6,0", &args)
    };
    assert!(succeeded(&run(
        &["--depth", depth.to_str().unwrap()],
        "given.png"
    )));
    assert!(succeeded(&run(&[], "estimated.png")));
    let pixels = |name: &str| image::open(dir.join(name)).unwrap().to_rgb8().into_raw();
    let (given, estimated) = (pixels("given.png"), pixels("estimated.png"));
    assert_eq!(given.len(), estimated.len());
    let differ = given.iter().zip(&estimated).filter(|(a, b)| a != b).count();
    assert!(differ * 20 > given.len(), "only {differ} values differ");

    // A depth map of another size, or one that is not 16-bit, names the file.
    let out = run(&["--depth", fixture().to_str().unwrap()], "bad.png");
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("bedroom.png"), "{stderr}");
    let out = run(
        &["--depth", depth.to_str().unwrap(), "--cycle"],
        "cycle.png",
    );
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--cycle"));

    // A batch over the split takes each panorama's map from the folder, by name; a panorama
    // whose map is missing is reported and the others are written.
    let depths = dir.join("depths");
    std::fs::create_dir_all(&depths).unwrap();
    for name in ["scene_00000_809176.png", "scene_00001_724495.png"] {
        std::fs::copy(data.join("source_depth").join(name), depths.join(name)).unwrap();
    }
    let out = pnvs(
        &dir,
        &[
            "synthesize",
            "--image",
            data.to_str().unwrap(),
            "--translation",
            "0,0.6,0",
            "--full-resolution",
            "--depth",
            depths.to_str().unwrap(),
            "-o",
            "views",
        ],
    );
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("scene_00002_405450.png"), "{stderr}");
    assert_eq!(
        names_in(&dir.join("views")),
        [
            "scene_00000_809176_x0.00_y0.60_z0.00.png",
            "scene_00001_724495_x0.00_y0.60_z0.00.png"
        ]
    );
    assert_eq!(
        pixels("views/scene_00000_809176_x0.00_y0.60_z0.00.png"),
        given
    );
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn a_tilted_capture_is_straightened_and_its_views_turned_back() {
    let dir = scratch("upright");
    let tilted = fixture().with_file_name("bedroom_tilted.png");
    let aligned = fixture();
    // At the source itself, the view is the panorama: in the input's orientation by default,
    // upright when asked.
    let out = synthesize(
        &dir,
        &tilted,
        "0,0,0",
        &["--full-resolution", "-o", "back.png"],
    );
    assert!(succeeded(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("straightened: pitch -29.9"), "{text}");
    let out = synthesize(
        &dir,
        &tilted,
        "0,0,0",
        &["--full-resolution", "--keep-upright", "-o", "up.png"],
    );
    assert!(succeeded(&out));
    let psnr = |a: &Path, b: &Path| -> f64 {
        let out = pnvs(
            &dir,
            &[
                "metrics",
                "--reference",
                a.to_str().unwrap(),
                "--image",
                b.to_str().unwrap(),
            ],
        );
        let text = String::from_utf8_lossy(&out.stdout).into_owned();
        let rest = &text[text.find("\"psnr\": ").unwrap() + 8..];
        rest.split(',').next().unwrap().parse().unwrap()
    };
    let (back, up) = (dir.join("back.png"), dir.join("up.png"));
    assert!(psnr(&tilted, &back) > 35.0 && psnr(&aligned, &back) < 20.0);
    assert!(psnr(&aligned, &up) > 35.0 && psnr(&tilted, &up) < 20.0);
    // Off takes it as it is; a given tilt is used as given; a bad one is refused.
    let out = synthesize(
        &dir,
        &tilted,
        "0,0,0",
        &["--upright", "off", "-o", "off.png"],
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("taken as upright"));
    let out = synthesize(
        &dir,
        &tilted,
        "0,0,0",
        &["--upright=-30,0", "-o", "given.png"],
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("pitch -30.00°, roll 0.00° (as given)"));
    let out = synthesize(
        &dir,
        &tilted,
        "0,0,0",
        &["--upright", "95,0", "-o", "bad.png"],
    );
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("pitch"));
    // The level bedroom is left as it is.
    let out = synthesize(&dir, &aligned, "0,0,0", &["-o", "level.png"]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("left as it is"));
}

#[test]
fn the_files_gpano_pose_and_cropped_area_are_read() {
    let dir = scratch("gpano");
    let gpano = fixture().with_file_name("bedroom_tilted_gpano.jpg");
    let out = synthesize(
        &dir,
        &gpano,
        "0,0,0",
        &["--keep-upright", "--full-resolution", "-o", "up.png"],
    );
    assert!(succeeded(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("pitch -30.10°, roll 0.00° (the file's GPano pose)"),
        "{text}"
    );
    // A panorama of 120° from top to bottom: with its GPano fields it is placed in the sphere,
    // and the view marks what the camera did not see (at the source: exactly the rows outside).
    let cropped = fixture().with_file_name("bedroom_cropped_gpano.jpg");
    let out = synthesize(
        &dir,
        &cropped,
        "0,0,0",
        &["--full-resolution", "-o", "c.png"],
    );
    assert!(succeeded(&out));
    assert!(String::from_utf8_lossy(&out.stdout).contains("placed in it"));
    let unseen = image::open(dir.join("c_unseen.png")).unwrap().into_luma8();
    assert_eq!(unseen.dimensions(), (1024, 512));
    let white = |rows: std::ops::Range<u32>| {
        let n = rows
            .clone()
            .flat_map(|j| (0..1024).map(move |i| (i, j)))
            .filter(|&(i, j)| unseen.get_pixel(i, j)[0] > 127)
            .count();
        n as f64 / (rows.len() * 1024) as f64
    };
    assert!(
        white(0..85) > 0.99 && white(428..512) > 0.99,
        "{} {}",
        white(0..85),
        white(428..512)
    );
    assert!(white(90..420) < 0.01, "{}", white(90..420));
    // Commands that take whole panoramas say so.
    let out = pnvs(
        &dir,
        &[
            "warp",
            "--image",
            cropped.to_str().unwrap(),
            "--layout",
            fixture()
                .with_file_name("bedroom.layout.json")
                .to_str()
                .unwrap(),
            "--move",
            "0,0,0",
            "-o",
            "w.png",
        ],
    );
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("covers only part of a 1024×512 sphere"),
        "{err}"
    );
    let bare = dir.join("bare.png");
    image::open(&cropped).unwrap().save(&bare).unwrap();
    let out = synthesize(&dir, &bare, "0,0,0", &["-o", "c.png"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("wider than 2:1") && err.contains("CroppedAreaTopPixels"),
        "{err}"
    );
}

/// An HDR panorama (the committed synthetic room's radiance, Radiance RGBE) moves to an HDR
/// view: the full-resolution composite as OpenEXR and Radiance HDR keeps values far above 1,
/// a PNG of it is the tone-mapped view, the stereo pair and `pnvs upright`'s straightened
/// panorama stay HDR; an HDR output for an 8-bit input and a broken HDR file fail with a
/// message.
#[test]
fn an_hdr_panorama_moves_to_an_hdr_view() {
    let dir = scratch("hdr");
    let fixtures = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/fixtures");
    let room = fixtures.join("synthetic_90000_627665.hdr");
    let layout = fixtures.join("synthetic_90000_627665.layout.txt");
    let layout = layout.to_str().unwrap();
    let common = [
        "--layout",
        layout,
        "--camera-height",
        "1.3463",
        "--full-resolution",
    ];
    let brightest = |name: &str| {
        let bytes = std::fs::read(dir.join(name)).unwrap();
        let map = pnvs_formats::radiance::decode(&bytes, &pnvs_core::Limits::DEFAULT).unwrap();
        assert_eq!(
            (map.image.width(), map.image.height()),
            (1024, 512),
            "{name}"
        );
        map.image.as_slice().iter().fold(0.0f32, |m, &x| m.max(x))
    };
    for name in ["view.exr", "view.hdr"] {
        let out = synthesize(
            &dir,
            &room,
            "0,0.5,0",
            &[&common[..], &["-o", name]].concat(),
        );
        assert!(succeeded(&out));
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(stdout.contains("Radiance HDR, exposure ×"), "{stdout}");
        let top = brightest(name);
        assert!(top > 2.0, "{name}: brightest {top}");
    }
    let out = synthesize(
        &dir,
        &room,
        "0,0.5,0",
        &[&common[..], &["-o", "view.png"]].concat(),
    );
    assert!(succeeded(&out));
    let png = image::open(dir.join("view.png")).unwrap().to_rgb8();
    assert_eq!(png.dimensions(), (1024, 512));
    let stereo = pnvs(
        &dir,
        &[
            "stereo",
            "--image",
            room.to_str().unwrap(),
            "--layout",
            layout,
            "-o",
            "pair.exr",
        ],
    );
    assert!(succeeded(&stereo));
    let bytes = std::fs::read(dir.join("pair.exr")).unwrap();
    let pair = pnvs_formats::radiance::decode(&bytes, &pnvs_core::Limits::DEFAULT).unwrap();
    assert_eq!((pair.image.width(), pair.image.height()), (1024, 1024));

    // Straightened by given angles, the radiance turns with it.
    let room_path = room.to_str().unwrap();
    let args = [
        "upright", "--image", room_path, "--pitch", "10", "--roll", "0", "-o", "up.exr",
    ];
    assert!(succeeded(&pnvs(&dir, &args)));
    assert!(brightest("up.exr") > 2.0);

    let out = synthesize(&dir, &fixture(), "0,0.2,0", &["-o", "ldr.exr"]);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("needs an HDR panorama (.hdr or .exr) as input"),
        "{stderr}"
    );
    assert!(!dir.join("ldr.exr").exists());

    let broken = dir.join("broken.hdr");
    let whole = std::fs::read(&room).unwrap();
    std::fs::write(&broken, &whole[..whole.len() / 3]).unwrap();
    let out = synthesize(&dir, &broken, "0,0.2,0", &["-o", "x.hdr"]);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("cannot decode this Radiance HDR file"),
        "{stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
    std::fs::remove_dir_all(dir).unwrap();
}
