//! The `pnvs` binary end to end: the warp on the real fixture, and clear errors (never a panic)
//! for bad files and arguments.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../tests/fixtures")
        .join(name)
}

fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("cli")
        .join(name);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn pnvs(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pnvs"))
        .args(args)
        .output()
        .unwrap()
}

fn warp(image: &Path, layout: &Path, extra: &[&str], out: &Path) -> Output {
    let mut args = vec![
        "warp",
        "--image",
        image.to_str().unwrap(),
        "--layout",
        layout.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    args.extend_from_slice(&["-o", out.to_str().unwrap()]);
    pnvs(&args)
}

/// Fails unless the command failed cleanly with a message containing `needle`.
fn assert_clean_failure(out: &Output, needle: &str) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "expected failure, stderr: {stderr}");
    assert!(!stderr.contains("panicked"), "panic: {stderr}");
    assert!(stderr.contains(needle), "expected {needle:?} in: {stderr}");
}

fn crc32(data: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in data {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xEDB8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

/// A PNG that only declares its size: signature, IHDR, IEND.
fn png_header_only(width: u32, height: u32) -> Vec<u8> {
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut chunk = |kind: &[u8], data: &[u8]| {
        png.extend_from_slice(&(data.len() as u32).to_be_bytes());
        let mut body = kind.to_vec();
        body.extend_from_slice(data);
        png.extend_from_slice(&body);
        png.extend_from_slice(&crc32(&body).to_be_bytes());
    };
    let mut ihdr = Vec::new();
    ihdr.extend_from_slice(&width.to_be_bytes());
    ihdr.extend_from_slice(&height.to_be_bytes());
    ihdr.extend_from_slice(&[8, 2, 0, 0, 0]);
    chunk(b"IHDR", &ihdr);
    chunk(b"IEND", &[]);
    png
}

#[test]
fn warps_the_real_bedroom() {
    let dir = scratch("bedroom");
    let out = dir.join("forward.png");
    let result = warp(
        &fixture("bedroom.png"),
        &fixture("bedroom.layout.json"),
        &["--move", "0,1.5,0"],
        &out,
    );
    assert!(
        result.status.success(),
        "{}",
        String::from_utf8_lossy(&result.stderr)
    );
    let stdout = String::from_utf8_lossy(&result.stdout);
    assert!(stdout.contains("8 walls"), "{stdout}");
    for path in [
        out.clone(),
        dir.join("forward_mask.png"),
        dir.join("forward_layout.png"),
    ] {
        let image = image::open(&path).unwrap();
        assert_eq!(
            (image.width(), image.height()),
            (1024, 512),
            "{}",
            path.display()
        );
    }
}

#[test]
fn hard_and_softmax_zbuffers_and_source_depth_run() {
    let dir = scratch("modes");
    for (k, extra) in [
        &["--zbuffer", "hard", "--no-upsample"][..],
        &["--zbuffer", "softmax", "--temperature", "0.05"],
        &["--weight-depth", "source", "--camera-height", "1.4"],
    ]
    .iter()
    .enumerate()
    {
        let mut args = vec!["--move", "-0.5,0.3,0"];
        args.extend_from_slice(extra);
        let out = dir.join(format!("mode{k}.png"));
        let result = warp(
            &fixture("bedroom.png"),
            &fixture("bedroom.layout.json"),
            &args,
            &out,
        );
        assert!(
            result.status.success(),
            "{extra:?}: {}",
            String::from_utf8_lossy(&result.stderr)
        );
    }
}

#[test]
fn bad_images_are_reported() {
    let dir = scratch("bad_images");
    let layout = fixture("bedroom.layout.json");
    let out = dir.join("out.png");

    let corrupt = dir.join("corrupt.png");
    let mut bytes = std::fs::read(fixture("bedroom.png")).unwrap();
    bytes.truncate(bytes.len() / 3);
    std::fs::write(&corrupt, &bytes).unwrap();
    assert_clean_failure(
        &warp(&corrupt, &layout, &["--move", "0,1,0"], &out),
        "cannot decode",
    );

    let huge = dir.join("huge.png");
    std::fs::write(&huge, png_header_only(200_000, 100_000)).unwrap();
    assert_clean_failure(
        &warp(&huge, &layout, &["--move", "0,1,0"], &out),
        "cannot decode",
    );

    let not_image = dir.join("text.png");
    std::fs::write(&not_image, "hello").unwrap();
    assert_clean_failure(
        &warp(&not_image, &layout, &["--move", "0,1,0"], &out),
        "text.png",
    );

    let square = dir.join("square.png");
    image::RgbImage::new(64, 64).save(&square).unwrap();
    assert_clean_failure(&warp(&square, &layout, &["--move", "0,1,0"], &out), "2:1");

    let missing = dir.join("missing.png");
    assert_clean_failure(
        &warp(&missing, &layout, &["--move", "0,1,0"], &out),
        "cannot open",
    );
}

#[test]
fn bad_layouts_and_moves_are_reported() {
    let dir = scratch("bad_layouts");
    let image = fixture("bedroom.png");
    let layout = fixture("bedroom.layout.json");
    let out = dir.join("out.png");
    let write = |name: &str, text: &str| {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        path
    };
    let odd = write("odd.txt", "100 100\n100 400\n300 100\n");
    assert_clean_failure(&warp(&image, &odd, &["--move", "0,1,0"], &out), "pairs");
    let garbage = write("garbage.txt", "100 100\n100 abc\n");
    assert_clean_failure(
        &warp(&image, &garbage, &["--move", "0,1,0"], &out),
        "line 2",
    );
    let json = write("bad.json", "{\"uv\": [[0.1, 0.2]");
    assert_clean_failure(
        &warp(&image, &json, &["--move", "0,1,0"], &out),
        "layout JSON",
    );
    let upside_down = write(
        "upside.txt",
        "100 400\n100 100\n400 400\n400 100\n700 400\n700 100\n900 400\n900 100\n",
    );
    assert_clean_failure(
        &warp(&image, &upside_down, &["--move", "0,1,0"], &out),
        "horizon",
    );
    let big = write("big.txt", &"1 1\n".repeat(300_000));
    assert_clean_failure(&warp(&image, &big, &["--move", "0,1,0"], &out), "bytes");

    assert_clean_failure(
        &warp(&image, &layout, &["--move", "0,9,0"], &out),
        "leaves the room",
    );
    assert_clean_failure(&warp(&image, &layout, &["--move", "0,1"], &out), "X,Y,Z");
    assert_clean_failure(
        &warp(&image, &layout, &["--move", "0,nan,0"], &out),
        "finite",
    );
    assert_clean_failure(
        &warp(
            &image,
            &layout,
            &["--move", "0,1,0", "--camera-height", "-1"],
            &out,
        ),
        "camera height",
    );
    assert_clean_failure(
        &warp(&image, &layout, &["--move", "0,1,0", "--d-max", "0"], &out),
        "--d-max must be a positive",
    );

    let depth = dir.join("depth.png");
    image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::new(64, 32)
        .save(&depth)
        .unwrap();
    let depth_arg = depth.to_str().unwrap();
    assert_clean_failure(
        &warp(
            &image,
            &layout,
            &["--move", "0,1,0", "--depth", depth_arg],
            &out,
        ),
        "64×32",
    );
}

fn sample_set(set: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../tests/data/pnvs")
        .join(set)
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let target = to.join(entry.file_name());
        if entry.file_type().unwrap().is_dir() {
            copy_dir(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), target).unwrap();
        }
    }
}

#[test]
fn eval_scores_the_committed_sample() {
    let (easy, hard) = (sample_set("easy"), sample_set("hard"));
    let csv = scratch("eval").join("scores.csv");
    let out = pnvs(&[
        "eval",
        "--data",
        easy.to_str().unwrap(),
        "--data",
        hard.to_str().unwrap(),
        "--split",
        "train",
        "--methods",
        "geometry,geometry-fill,geometry-fill-full",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("| geometry-fill |")
            && stdout.contains("easy PSNR")
            && stdout.contains("the source sees / does not see")
            && stdout.contains("0 bad samples"),
        "{stdout}"
    );
    let rows = std::fs::read_to_string(&csv).unwrap();
    assert!(
        rows.lines().count() > 1 && rows.starts_with("set,name,method"),
        "{rows}"
    );
    // Filling holes never scores below leaving them black.
    let mean = |method: &str, col: usize| {
        let values: Vec<f64> = rows
            .lines()
            .skip(1)
            .filter(|l| l.split(',').nth(2) == Some(method))
            .map(|l| l.split(',').nth(col).unwrap().parse().unwrap())
            .collect();
        values.iter().sum::<f64>() / values.len() as f64
    };
    assert!(mean("geometry-fill", 5) > mean("geometry", 5));
    // Without --downsample the renders are the evaluation size: the -full method is the same.
    assert_eq!(mean("geometry-fill-full", 5), mean("geometry-fill", 5));
    // What the source does not see is filled worse than what it sees is reproduced.
    let hard_rows = rows
        .lines()
        .filter(|l| l.starts_with("hard,") && l.split(',').nth(2) == Some("geometry-fill"));
    for row in hard_rows {
        let fields: Vec<&str> = row.split(',').collect();
        let (seen, unseen): (f64, f64) = (fields[8].parse().unwrap(), fields[9].parse().unwrap());
        assert!(seen > unseen + 3.0, "{row}");
    }
    // The z-buffer settings are checked before anything runs.
    let out = pnvs(&[
        "eval",
        "--data",
        hard.to_str().unwrap(),
        "--zbuffer",
        "softmax",
        "--temperature",
        "0",
    ]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--temperature must be a positive"));
}

#[test]
fn eval_reports_bad_samples_and_stops_when_strict() {
    let dir = scratch("eval_bad").join("hard");
    let _ = std::fs::remove_dir_all(&dir);
    copy_dir(&sample_set("hard"), &dir);
    let split = std::fs::read_to_string(dir.join("train.txt")).unwrap()
        + &std::fs::read_to_string(dir.join("val.txt")).unwrap();
    std::fs::write(dir.join("all.txt"), &split).unwrap();
    let names: Vec<String> = split
        .lines()
        .map(|l| l.split_whitespace().take(2).collect::<Vec<_>>().join("_"))
        .collect();
    let first = &names[0];
    let last = names.last().unwrap();
    // A missing target image, a truncated source PNG, a bad camera line, a wrong-size target.
    std::fs::remove_file(dir.join(format!("target_image/{first}_0.png"))).unwrap();
    let png = dir.join(format!("source_image/{last}.png"));
    let bytes = std::fs::read(&png).unwrap();
    std::fs::write(&png, &bytes[..bytes.len() / 2]).unwrap();
    std::fs::write(
        dir.join(format!("target_camera/{first}_1.txt")),
        "12 abc 7\n",
    )
    .unwrap();
    image::RgbImage::new(64, 32)
        .save(dir.join(format!("target_image/{first}_2.png")))
        .unwrap();
    std::fs::write(dir.join("val.txt"), "scene_x 1\n").unwrap();

    let d = dir.to_str().unwrap();
    let out = pnvs(&["eval", "--data", d, "--split", "all"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(!stderr.contains("panicked"));
    assert!(
        stderr.contains(&format!("target_image/{first}_0.png")),
        "{stderr}"
    );
    assert!(
        stderr.contains(&format!("source_image/{last}.png")),
        "{stderr}"
    );
    assert!(
        stderr.contains(&format!("target_camera/{first}_1.txt")),
        "{stderr}"
    );
    assert!(
        stderr.contains(&format!("target_image/{first}_2.png")) && stderr.contains("64×32"),
        "{stderr}"
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains(&format!("{} bad samples", 3 + 3)),
        "{stdout}"
    );

    assert_clean_failure(
        &pnvs(&["eval", "--data", d, "--split", "all", "--strict"]),
        "target_image",
    );
    assert_clean_failure(
        &pnvs(&["eval", "--data", d, "--split", "val"]),
        "scene room index",
    );
    assert_clean_failure(
        &pnvs(&["eval", "--data", d, "--split", "missing"]),
        "missing.txt",
    );
}

#[test]
fn missing_rate_grows_with_the_translation() {
    let csv = scratch("missing").join("rates.csv");
    let data = sample_set("hard");
    let out = pnvs(&[
        "missing-rate",
        "--data",
        data.to_str().unwrap(),
        "--split",
        "val",
        "--distances",
        "0.1,1.5",
        "--directions",
        "2",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rows: Vec<Vec<String>> = std::fs::read_to_string(&csv)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(str::to_owned).collect())
        .collect();
    assert_eq!(rows.len(), 4);
    let rate = |d: &str, up: &str| {
        rows.iter().find(|r| r[0] == d && r[1] == up).unwrap()[2]
            .parse::<f64>()
            .unwrap()
    };
    for up in ["none", "2x"] {
        assert!(rate("0.1", up) < rate("1.5", up), "{rows:?}");
    }
    // Upsampling before the splat leaves fewer holes.
    assert!(rate("1.5", "2x") < rate("1.5", "none"), "{rows:?}");
}

/// The number after `label` on the line of `stdout` that starts with it.
fn figure_after(stdout: &str, label: &str) -> f64 {
    let line = stdout
        .lines()
        .find(|l| l.starts_with(label))
        .unwrap_or_else(|| panic!("no {label:?} in: {stdout}"));
    line[label.len()..].trim().parse().unwrap()
}

/// The entries `key: a / b` of the line of `stdout` that starts with `label`, in order.
fn listed(stdout: &str, label: &str) -> Vec<(String, f64, f64)> {
    let line = stdout
        .lines()
        .find(|l| l.starts_with(label))
        .unwrap_or_else(|| panic!("no {label:?} in: {stdout}"));
    line[label.len()..]
        .split(", ")
        .map(|entry| {
            let (key, pair) = entry.split_once(": ").unwrap();
            let (a, b) = pair.split_once(" / ").unwrap();
            (key.to_owned(), a.parse().unwrap(), b.parse().unwrap())
        })
        .collect()
}

/// `pnvs eval-reference` on the real bedroom and its layout file, over `turns` turns.
fn eval_reference_bedroom(turns: &str) -> Output {
    pnvs(&[
        "eval-reference",
        "--image",
        fixture("bedroom.png").to_str().unwrap(),
        "--layout",
        fixture("bedroom.layout.json").to_str().unwrap(),
        "--turns",
        turns,
    ])
}

#[test]
fn eval_reference_scores_the_bedroom_corner_by_corner() {
    let out = eval_reference_bedroom("3");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let median = figure_after(&stdout, "corner error (median, 1024×512 px):");
    let iou = figure_after(&stdout, "3D IoU:");
    // The shipped networks' floor on this photograph: 12 px and 0.78.
    assert!(median <= 12.0 && iou >= 0.78, "{stdout}");
    let corners = listed(
        &stdout,
        "by reference corner (column: ceiling / floor px): ",
    );
    let line = format!("{corners:?}");
    let columns: Vec<f64> = corners.iter().map(|c| c.0.parse().unwrap()).collect();
    let mut errors: Vec<f64> = corners.iter().flat_map(|c| [c.1, c.2]).collect();
    // The reference's 8 corners, one hidden from the camera by a wall.
    assert_eq!(columns.len(), 7, "{line}");
    assert!(columns.iter().all(|c| (0.0..1024.0).contains(c)), "{line}");
    // The median is the upper median of the listed errors (printed to 2 decimals).
    errors.sort_by(f64::total_cmp);
    assert!((errors[errors.len() / 2] - median).abs() < 0.006, "{line}");
    // Turned by 0, 4 and 8 columns (one network column is 4 of 1024): the first is the
    // panorama as it is, and the means are those of the turns listed.
    let turns = listed(&stdout, "by turn (columns: corner error px / 3D IoU): ");
    let line = format!("{turns:?}");
    assert_eq!(
        turns.iter().map(|t| t.0.as_str()).collect::<Vec<_>>(),
        ["0", "4", "8"]
    );
    assert!((turns[0].1 - median).abs() < 0.006 && (turns[0].2 - iou).abs() < 6e-5);
    // The layout file turns with the panorama: every turn holds the floor. A turn of a few
    // degrees barely moves the IoU, but left unturned the file's corners would stand the turn
    // away from the fitted ones (8 columns: 15.1 px). G_L, which downsamples by 16, reads the
    // turned panoramas differently.
    assert!(turns.iter().all(|t| t.1 <= 12.0 && t.2 >= 0.78), "{line}");
    assert!(turns[1..].iter().any(|t| t.2 != turns[0].2), "{line}");
    let summary = stdout
        .lines()
        .find(|l| l.starts_with("over 3 turns: "))
        .unwrap();
    let mean_iou = turns.iter().map(|t| t.2).sum::<f64>() / 3.0;
    let mean_error = turns.iter().map(|t| t.1).sum::<f64>() / 3.0;
    // The means are of the unrounded figures: within a rounding step of the listed ones'.
    let after = |key: &str| -> f64 {
        let rest = summary.split(key).nth(1).unwrap();
        rest.split([' ', ',']).next().unwrap().parse().unwrap()
    };
    assert!(
        (after("mean corner error ") - mean_error).abs() < 0.01,
        "{summary}"
    );
    assert!(summary.contains(" px (0 without a fit)"), "{summary}");
    assert!((after("mean 3D IoU ") - mean_iou).abs() < 1e-4, "{summary}");
    let least = turns.iter().map(|t| t.2).fold(f64::INFINITY, f64::min);
    assert!(summary.ends_with(&format!("least {least:.4}")), "{summary}");
    assert_clean_failure(&eval_reference_bedroom("0"), "--turns");
}

#[test]
fn layout_fits_maps_of_the_bedroom() {
    use pnvs_core::{
        CameraHeight, CornerOptions, Equirect, FeatureMap, Room, Sigma, draw_boundaries,
        draw_corners,
    };
    let dir = scratch("layout");
    let grid = Equirect::new(1024, 512).unwrap();
    let given = pnvs_tools::files::read_layout(&fixture("bedroom.layout.json"), grid)
        .unwrap()
        .points;
    let room = Room::from_corners(
        grid,
        &given,
        CameraHeight::new(1.6).unwrap(),
        CornerOptions::default(),
    )
    .unwrap();
    let (mut b, mut c) = (
        FeatureMap::zeros(3, 512, 1024).unwrap(),
        FeatureMap::zeros(1, 512, 1024).unwrap(),
    );
    draw_boundaries(&room, b.view_mut(), Sigma::default()).unwrap();
    draw_corners(&room, c.view_mut(), Sigma::default()).unwrap();
    // 8-bit maps, as a network's output would be saved.
    pnvs_tools::image_io::to_rgb8(b.view())
        .unwrap()
        .save(dir.join("b.png"))
        .unwrap();
    let q = |x: f32| (x.clamp(0.0, 1.0) * 255.0).round() as u8;
    image::GrayImage::from_raw(1024, 512, c.as_slice().iter().map(|&x| q(x)).collect())
        .unwrap()
        .save(dir.join("c.png"))
        .unwrap();
    let (bp, cp) = (dir.join("b.png"), dir.join("c.png"));
    for json in [false, true] {
        let out = dir.join(if json { "layout.json" } else { "layout.txt" });
        let mut args = vec![
            "layout",
            "--boundary",
            bp.to_str().unwrap(),
            "--corner",
            cp.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ];
        if json {
            args.push("--json");
        }
        let result = pnvs(&args);
        assert!(
            result.status.success(),
            "{}",
            String::from_utf8_lossy(&result.stderr)
        );
        assert!(
            String::from_utf8_lossy(&result.stdout).contains("8 corners"),
            "{}",
            String::from_utf8_lossy(&result.stdout)
        );
        let points = pnvs_tools::files::read_layout(&out, grid).unwrap().points;
        assert_eq!(points.len(), given.len());
        // Same corners as the given layout (polygon order may start elsewhere).
        for p in &given {
            let best = points
                .iter()
                .map(|q| (*q - *p).length())
                .fold(f64::INFINITY, f64::min);
            assert!(best < 1.5, "{p} not found (best {best})");
        }
    }
    // Maps with no boundaries are a clear error.
    let blank = dir.join("blank.png");
    image::GrayImage::new(64, 32).save(&blank).unwrap();
    assert_clean_failure(
        &pnvs(&[
            "layout",
            "--boundary",
            blank.to_str().unwrap(),
            "--corner",
            blank.to_str().unwrap(),
            "-o",
            dir.join("y.txt").to_str().unwrap(),
        ]),
        "floor boundary",
    );
}

#[test]
fn layout_maps_draw_the_fitted_rooms_layout_depth() {
    let dir = scratch("fitted").join("hard");
    let _ = std::fs::remove_dir_all(&dir);
    copy_dir(&sample_set("hard"), &dir);
    let d = dir.to_str().unwrap();
    // The fitted layout depth is drawn where the networks run: any other size is refused.
    let out = pnvs(&[
        "layout-maps",
        d,
        "--resolution",
        "64x128",
        "--fitted",
        "shipped",
    ]);
    assert_clean_failure(&out, "networks' size");
    let out = pnvs(&[
        "layout-maps",
        d,
        "--resolution",
        "128x256",
        "--fitted",
        "shipped",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let sources = std::fs::read_dir(dir.join("source_image")).unwrap().count();
    assert!(
        String::from_utf8_lossy(&out.stdout)
            .contains(&format!("fitted layout depth of {sources} sources")),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    for entry in std::fs::read_dir(dir.join("source_image")).unwrap() {
        let name = entry.unwrap().file_name();
        let fitted = image::open(dir.join("source_fitted_depth").join(&name))
            .unwrap()
            .into_luma16();
        let truth = image::open(dir.join("source_layout_depth").join(&name))
            .unwrap()
            .into_luma16();
        assert_eq!(fitted.dimensions(), (256, 128));
        // A room near the true one: every pixel has a distance, mostly within 25 % of the true
        // room's.
        let close = fitted
            .pixels()
            .zip(truth.pixels())
            .filter(|(f, t)| {
                let (f, t) = (f64::from(f.0[0]), f64::from(t.0[0]));
                f > 0.0 && (f - t).abs() <= 0.25 * t
            })
            .count();
        assert!(fitted.pixels().all(|p| p.0[0] > 0), "{name:?}");
        assert!(
            close * 10 >= 256 * 128 * 7,
            "{name:?}: {close} close pixels"
        );
    }
}

#[test]
fn upright_straightens_a_tilted_bedroom_and_copies_a_level_one() {
    let dir = scratch("upright");
    let tilted = dir.join("tilted.png");
    let out = pnvs(&[
        "upright",
        "--image",
        fixture("bedroom.png").to_str().unwrap(),
        "--pitch",
        "8",
        "--roll",
        "-5",
        "-o",
        tilted.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Straightening by (8°, −5°) turns a level room the other way: found as −8°, 5°.
    let straight = dir.join("straight.png");
    let out = pnvs(&[
        "upright",
        "--image",
        tilted.to_str().unwrap(),
        "-o",
        straight.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    let number = |key: &str| -> f64 {
        let rest = &text[text.find(key).unwrap() + key.len()..];
        rest.split('°').next().unwrap().trim().parse().unwrap()
    };
    let (pitch, roll) = (number("pitch "), number("roll "));
    assert!(
        (pitch + 8.0).abs() < 0.5 && (roll - 5.0).abs() < 0.5,
        "{text}"
    );
    assert!(text.contains("rotation applied"), "{text}");
    // The level bedroom is copied unchanged.
    let copy = dir.join("copy.png");
    let out = pnvs(&[
        "upright",
        "--image",
        fixture("bedroom.png").to_str().unwrap(),
        "-o",
        copy.to_str().unwrap(),
    ]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("copied unchanged"));
    // A blank panorama has no vertical to find: a clean failure that says why.
    let blank = dir.join("blank.png");
    image::RgbImage::from_pixel(256, 128, image::Rgb([90, 90, 90]))
        .save(&blank)
        .unwrap();
    let out = pnvs(&[
        "upright",
        "--image",
        blank.to_str().unwrap(),
        "-o",
        copy.to_str().unwrap(),
    ]);
    assert_clean_failure(&out, "too few straight edges");
    let out = pnvs(&[
        "upright",
        "--image",
        fixture("bedroom.png").to_str().unwrap(),
        "--pitch",
        "95",
        "--roll",
        "0",
        "-o",
        copy.to_str().unwrap(),
    ]);
    assert_clean_failure(&out, "pitch");
}
