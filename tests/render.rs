//! `bubbly render` and `bubbly export`: a short recorded run drawn with each colouring its
//! cloud supports, and written as ParaView files that read back as the cloud.

use bubbly::render::colour::phase_colour;
use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bubbly(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_bubbly"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap()
}

fn text(out: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

/// A coarse Hysing bubble (800 particles) to t = 0.05 under the node namespace `/tank`, so
/// that the reader has to find the channels by type, not by the default topic names.
fn record(dir: &Path) -> PathBuf {
    let node = dir.join("node.toml");
    std::fs::write(&node, "[node]\nnamespace = \"/tank\"\n").unwrap();
    let mcap = dir.join("run.mcap");
    let out = bubbly(&[
        "run",
        "config/scenes/hysing1.toml",
        "--offline",
        "--set",
        "numerics.dx=0.05",
        "--set",
        "numerics.end_time=0.05",
        "--node",
        node.to_str().unwrap(),
        "--out",
        mcap.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out));
    mcap
}

/// Width, height and pixels of a PNG.
fn decode(path: &Path) -> (u32, u32, Vec<[u8; 3]>) {
    let file = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    let mut reader = png::Decoder::new(file).read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    let pixels = buf[..info.buffer_size()]
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    (info.width, info.height, pixels)
}

#[test]
fn renders_each_colouring_the_cloud_has_and_names_the_fields_when_one_is_missing() {
    let dir = std::env::temp_dir().join(format!("bubbly-render-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mcap = record(&dir);
    let render = |color: &str, time: &str| {
        let png = dir.join(format!("{color}.png"));
        let out = bubbly(&[
            "render",
            mcap.to_str().unwrap(),
            "--time",
            time,
            "--color",
            color,
            "--width",
            "400",
            "--out",
            png.to_str().unwrap(),
        ]);
        (out, png)
    };

    for color in ["phase", "pressure", "speed"] {
        let (out, png) = render(color, "0.05");
        assert!(out.status.success(), "{color}: {}", text(&out));
        assert!(
            text(&out).contains("drew /tank/particles at t = 0.05 s"),
            "{}",
            text(&out)
        );
        let (width, height, pixels) = decode(&png);
        assert_eq!(width, 400, "{color}");
        assert!(
            height > width,
            "the 1 m × 2 m tank keeps its aspect ratio: {height}"
        );
        let row_of = |k: usize| k / width as usize;
        if color == "phase" {
            // The bubble (gas, phase 0) sits low in the tank: y points up in the picture.
            let gas: Vec<usize> = (0..pixels.len())
                .filter(|&k| pixels[k] == phase_colour(0))
                .collect();
            let liquid = pixels.iter().filter(|&&p| p == phase_colour(1)).count();
            assert!(
                gas.len() > 500 && liquid > 5 * gas.len(),
                "{} {liquid}",
                gas.len()
            );
            let mean_row = gas.iter().map(|&k| row_of(k)).sum::<usize>() / gas.len();
            assert!(
                mean_row > 6 * height as usize / 10,
                "gas at row {mean_row} of {height}"
            );
        } else {
            // The left half holds the plot, not the colour bar: the field itself varies.
            let left: HashSet<[u8; 3]> = (0..pixels.len())
                .filter(|&k| k % (width as usize) < width as usize / 2)
                .map(|k| pixels[k])
                .collect();
            assert!(left.len() > 10, "{color}: {} colours", left.len());
        }
    }

    let (out, _) = render("temperature", "0.05");
    assert!(!out.status.success());
    let message = text(&out);
    assert!(
        message.contains("no `temperature` field") && message.contains("x, y, z, vx, vy"),
        "{message}"
    );

    // A picture named for another format is refused before anything is drawn.
    let jpg = dir.join("phase.jpg");
    let out = bubbly(&[
        "render",
        mcap.to_str().unwrap(),
        "--time",
        "0.05",
        "--out",
        jpg.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    assert!(
        text(&out).contains("must end in .png") && !jpg.exists(),
        "{}",
        text(&out)
    );

    let (out, png) = render("phase", "7");
    assert!(out.status.success(), "{}", text(&out));
    assert!(
        text(&out).contains("outside the recording"),
        "{}",
        text(&out)
    );
    assert!(text(&out).contains("t = 0.05 s"), "{}", text(&out));
    assert!(png.exists());
    std::fs::remove_dir_all(&dir).ok();
}

/// `bubbly validate --pictures` draws the run as it goes, without a recording: a coarse
/// Hysing bubble at each multiple of the interval, the gas low in the tank.
#[test]
fn validate_draws_its_run_at_the_picture_times() {
    let dir = std::env::temp_dir().join(format!("bubbly-validate-pictures-{}", std::process::id()));
    let validate = |interval: &str| {
        bubbly(&[
            "validate",
            "hysing1",
            "--resolution",
            "5",
            "--set",
            "numerics.end_time=0.06",
            "--pictures",
            dir.to_str().unwrap(),
            "--picture-interval",
            interval,
        ])
    };
    let out = validate("0");
    assert_eq!(out.status.code(), Some(2), "bad input: {}", text(&out));
    assert!(
        text(&out).contains("--picture-interval must be a positive"),
        "{}",
        text(&out)
    );

    // At t = 0.06 the bubble is far from its reference rise: the case runs and misses.
    let out = validate("0.03");
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    assert!(text(&out).contains("references and targets are for the case as shipped"));
    let mut drawn: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    drawn.sort();
    assert_eq!(drawn, ["hysing1_t0.03.png", "hysing1_t0.06.png"]);
    let (width, height, pixels) = decode(&dir.join("hysing1_t0.06.png"));
    assert_eq!(width, 800);
    let gas: Vec<usize> = (0..pixels.len())
        .filter(|&k| pixels[k] == phase_colour(0))
        .collect();
    assert!(gas.len() > 500, "{} gas pixels", gas.len());
    let mean_row = gas.iter().map(|&k| k / width as usize).sum::<usize>() / gas.len();
    assert!(
        mean_row > 6 * height as usize / 10,
        "gas at row {mean_row} of {height}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// `bubbly run` keeps a recording of other settings: a second run with another end time
/// records to `<out>.1.mcap` and says so, a rerun of the same settings overwrites, and
/// `--force` overwrites whatever is there. `--version` and the recording's metadata name the
/// commit the binary was built from.
#[test]
fn a_run_keeps_a_recording_of_other_settings() {
    let dir = std::env::temp_dir().join(format!("bubbly-keep-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mcap = dir.join("run.mcap");
    let run = |end: &str, force: bool| {
        let end = format!("numerics.end_time={end}");
        let mut args = vec!["run", "config/scenes/hysing1.toml", "--offline"];
        args.extend(["--set", "numerics.dx=0.05", "--set", &end]);
        args.extend(["--out", mcap.to_str().unwrap()]);
        if force {
            args.push("--force");
        }
        let out = bubbly(&args);
        assert!(out.status.success(), "{}", text(&out));
        text(&out)
    };
    let scene_of = |path: &Path| {
        let texts = bubbly::record::read::attachments_of(path, &["scene.toml"]);
        texts[0].clone().unwrap()
    };
    run("0.01", false);
    let first = scene_of(&mcap);
    let said = run("0.02", false);
    let numbered = dir.join("run.1.mcap");
    assert!(
        said.contains("holds a recording of other settings") && said.contains("run.1.mcap"),
        "{said}"
    );
    assert_eq!(scene_of(&mcap), first, "the first recording is kept");
    assert_ne!(scene_of(&numbered), first);
    let said = run("0.01", false);
    assert!(
        !said.contains("other settings"),
        "the same settings overwrite: {said}"
    );
    assert!(!dir.join("run.2.mcap").exists());
    run("0.02", true);
    assert_eq!(scene_of(&mcap), scene_of(&numbered), "--force overwrote");

    let version = text(&bubbly(&["--version"]));
    let commit = version
        .split("(commit ")
        .nth(1)
        .and_then(|rest| rest.split(')').next())
        .unwrap_or_else(|| panic!("{version}"));
    assert!(!commit.is_empty(), "{version}");
    let bytes = std::fs::read(&mcap).unwrap();
    let metadata = String::from_utf8_lossy(&bytes);
    assert!(metadata.contains("bubbly_commit") && metadata.contains(commit));
    std::fs::remove_dir_all(&dir).ok();
}

/// The small separator at its start: its walls (the diverter, the weir) drawn grey, its
/// feed on the left green, its outlets red, each where the scene puts it.
#[test]
fn render_draws_the_walls_inlets_and_outlets() {
    use bubbly::render::colour::{INLET_COLOUR, OUTLET_COLOUR, WALL_COLOUR};
    let dir = std::env::temp_dir().join(format!("bubbly-render-openings-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mcap = dir.join("separator.mcap");
    let out = bubbly(&[
        "run",
        "config/scenes/separator_small.toml",
        "--offline",
        "--set",
        "numerics.end_time=0.001",
        "--out",
        mcap.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out));
    let png = dir.join("separator.png");
    let out = bubbly(&[
        "render",
        mcap.to_str().unwrap(),
        "--time",
        "0",
        "--out",
        png.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out));
    let (width, _, pixels) = decode(&png);
    // The mean x (in pixels) of each colour: the feed lies left of the diverter, which lies
    // left of the weir and outlets.
    let mean_x = |colour: [u8; 3]| {
        let xs: Vec<f64> = (0..pixels.len())
            .filter(|&k| pixels[k] == colour)
            .map(|k| (k % width as usize) as f64)
            .collect();
        assert!(xs.len() > 20, "{colour:?}: {} pixels", xs.len());
        xs.iter().sum::<f64>() / xs.len() as f64
    };
    let (inlet, wall, outlet) = (
        mean_x(INLET_COLOUR),
        mean_x(WALL_COLOUR),
        mean_x(OUTLET_COLOUR),
    );
    assert!(
        inlet < wall && wall < outlet,
        "inlet {inlet}, walls {wall}, outlets {outlet}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// `bubbly replay --compare` of a run under the namespace `/tank` finds every message the
/// same and exits 0; a file that is not a recording is bad input (2); `run --commands`
/// takes a recording's inputs, and a `--remap` that is not FROM=TO is bad input.
#[test]
fn replay_compares_a_recording_from_the_command_line() {
    let dir = std::env::temp_dir().join(format!("bubbly-replay-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mcap = record(&dir);
    let out = bubbly(&["replay", mcap.to_str().unwrap(), "--compare"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    assert!(text(&out).contains("identical:"), "{}", text(&out));
    let out = bubbly(&["replay", "Cargo.toml", "--compare"]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    assert!(
        text(&out).contains("not a readable MCAP file"),
        "{}",
        text(&out)
    );
    // A recording drives a new run with what its node received, and says so.
    let driven = dir.join("driven.mcap");
    let (mcap, driven) = (mcap.to_str().unwrap(), driven.to_str().unwrap());
    let run = |remap: &str| {
        bubbly(&[
            "run",
            "config/scenes/hysing1.toml",
            "--offline",
            "--set",
            "numerics.dx=0.05",
            "--set",
            "numerics.end_time=0.02",
            "--out",
            driven,
            "--commands",
            mcap,
            "--remap",
            remap,
        ])
    };
    let out = run("a=b");
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    assert!(text(&out).contains("driven by"), "{}", text(&out));
    let out = run("a");
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    assert!(
        text(&out).contains("--remap a: expected FROM=TO"),
        "{}",
        text(&out)
    );
    // A run resumed to a later end time is recorded in two parts; the second replays from
    // the first across the resumption, the first part's end (its status said finished)
    // included.
    let (ck, parts) = (dir.join("run.ck"), dir.join("parts.mcap"));
    for end in ["0.05", "0.1"] {
        let out = bubbly(&[
            "run",
            "config/scenes/heated_bubble.toml",
            "--offline",
            "--set",
            "numerics.dx=0.05",
            "--set",
            &format!("numerics.end_time={end}"),
            "--checkpoint",
            ck.to_str().unwrap(),
            "--out",
            parts.to_str().unwrap(),
        ]);
        assert!(out.status.success(), "{}", text(&out));
    }
    let second = dir.join("parts.part2.mcap");
    let out = bubbly(&["replay", second.to_str().unwrap(), "--compare"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    assert!(text(&out).contains("in 2 parts"), "{}", text(&out));
    // A golden recording recorded again on purpose replays identically.
    let golden = dir.join("golden.mcap");
    std::fs::copy("tests/golden/heater_change.mcap", &golden).unwrap();
    let golden = golden.to_str().unwrap();
    let out = bubbly(&["replay", golden, "--rebless"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    assert!(
        text(&out).contains("2 received re-applied"),
        "{}",
        text(&out)
    );
    let out = bubbly(&["replay", golden, "--compare"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    std::fs::remove_dir_all(&dir).ok();
}

/// `bubbly export --vtk` of a run under `/tank` (found by type) writes one .vtp a cloud and
/// a contours set, listed with their times in the .pvd files; read back by vtkio, each
/// cloud file holds the cloud's positions, velocity and fields, each contours file one
/// closed line a body with its area.
#[test]
fn export_writes_a_paraview_series_that_reads_back_as_the_cloud() {
    use vtkio::model::{Attribute, DataSet, IOBuffer, Piece, VertexNumbers};
    let dir = std::env::temp_dir().join(format!("bubbly-export-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mcap = record(&dir);
    let vtk = dir.join("vtk");
    let out = bubbly(&[
        "export",
        mcap.to_str().unwrap(),
        "--vtk",
        vtk.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out));
    let pvd = std::fs::read_to_string(vtk.join("particles.pvd")).unwrap();
    let times: Vec<&str> = pvd
        .split("timestep=\"")
        .skip(1)
        .map(|s| s.split('"').next().unwrap())
        .collect();
    assert_eq!(times, ["0", "0.05"], "{pvd}");
    let piece = |file: &str| {
        let vtk = vtkio::Vtk::import(vtk.join(file)).unwrap();
        let DataSet::PolyData { mut pieces, .. } = vtk.data else {
            panic!("{file} is not PolyData");
        };
        let Piece::Inline(piece) = pieces.remove(0) else {
            panic!("{file}: not an inline piece");
        };
        *piece
    };
    let array = |arrays: &[Attribute], name: &str| -> IOBuffer {
        arrays
            .iter()
            .find_map(|a| match a {
                Attribute::DataArray(d) if d.name == name => Some(d.data.clone()),
                _ => None,
            })
            .unwrap_or_else(|| panic!("no array {name}"))
    };
    let f32s = |b: IOBuffer| -> Vec<f32> { b.cast_into::<f32>().unwrap() };
    for (k, time) in [0.0, 0.05].into_iter().enumerate() {
        let snapshot = bubbly::record::read::snapshot_at(&mcap, time).unwrap();
        let cloud = &snapshot.cloud;
        let field = |name: &str| -> Vec<f32> {
            cloud
                .field_values(name)
                .unwrap()
                .iter()
                .map(|&v| v as f32)
                .collect()
        };
        let particles = piece(&format!("particles_{k:05}.vtp"));
        assert_eq!(particles.num_points(), cloud.point_count());
        let points = f32s(particles.points.clone());
        let (x, y) = (field("x"), field("y"));
        for i in 0..cloud.point_count() {
            assert_eq!(points[3 * i..3 * i + 3], [x[i], y[i], 0.0], "point {i}");
        }
        let velocity = f32s(array(&particles.data.point, "velocity"));
        let (vx, vy) = (field("vx"), field("vy"));
        assert!((0..x.len()).all(|i| velocity[3 * i] == vx[i] && velocity[3 * i + 1] == vy[i]));
        assert_eq!(
            f32s(array(&particles.data.point, "pressure")),
            field("pressure")
        );
        let IOBuffer::U32(ids) = array(&particles.data.point, "id") else {
            panic!("id is not UInt32");
        };
        let recorded: Vec<u32> = field("id").iter().map(|&v| v as u32).collect();
        assert_eq!(ids, recorded);
        // The contours: one closed line a body, its area a cell array.
        let bodies = snapshot.contours.expect("the run has contours");
        let contours = piece(&format!("contours_{k:05}.vtp"));
        let Some(VertexNumbers::XML { offsets, .. }) = contours.lines.clone() else {
            panic!("contours_{k:05}.vtp has no lines");
        };
        assert_eq!(offsets.len(), bodies.contours.len());
        let IOBuffer::F64(area) = array(&contours.data.cell, "area") else {
            panic!("area is not Float64");
        };
        let expected: Vec<f64> = bodies.contours.iter().map(|c| c.area).collect();
        assert_eq!(area, expected);
        assert!(
            !expected.is_empty(),
            "the bubble has a contour at t = {time}"
        );
    }
    // Not a recording: an error naming the file, nothing written.
    let bad = dir.join("node.toml");
    let out = bubbly(&[
        "export",
        bad.to_str().unwrap(),
        "--vtk",
        dir.join("bad").to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    assert!(text(&out).contains("node.toml"), "{}", text(&out));
    assert!(!dir.join("bad").exists());
    std::fs::remove_dir_all(&dir).ok();
}

/// `bubbly plot`: a series CSV with a reference column draws one panel a series (PNG and
/// SVG, the SVG naming each series and the key); a recording's metrics list and plot by
/// name; an unknown series is refused, naming what there is.
#[test]
fn plot_draws_series_csvs_and_recorded_metrics() {
    let dir = std::env::temp_dir().join(format!("bubbly-plot-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("series.csv");
    let rows: String = (0..=40)
        .map(|k| {
            let t = k as f64 * 0.05;
            format!("{t},{},{},{}\n", t.sin(), t.sin() * 1.01, t * t)
        })
        .collect();
    std::fs::write(&csv, format!("time,wave,wave_reference,square\n{rows}")).unwrap();
    let png = dir.join("series.png");
    let out = bubbly(&[
        "plot",
        csv.to_str().unwrap(),
        "--out",
        png.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out));
    let (width, height, pixels) = decode(&png);
    assert_eq!((width, height), (900, 40 + 2 * 220));
    // Both lines are drawn: the series' blue and the reference's orange.
    for colour in [[31, 89, 166], [230, 120, 20]] {
        let n = pixels.iter().filter(|&&p| p == colour).count();
        assert!(n > 200, "{colour:?}: {n} pixels");
    }
    let svg = dir.join("series.svg");
    let out = bubbly(&[
        "plot",
        csv.to_str().unwrap(),
        "--out",
        svg.to_str().unwrap(),
        "--series",
        "square,wave",
    ]);
    assert!(out.status.success(), "{}", text(&out));
    let svg_text = std::fs::read_to_string(&svg).unwrap();
    assert!(svg_text.starts_with("<svg"));
    let at = |name: &str| {
        svg_text
            .find(&format!("\n{name}\n"))
            .unwrap_or_else(|| panic!("no {name}"))
    };
    assert!(at("square") < at("wave"), "panels in the order asked for");
    assert!(svg_text.contains("\nreference\n"));
    // A recording: its metrics by name.
    let mcap = record(&dir);
    let out = bubbly(&["plot", mcap.to_str().unwrap(), "--list"]);
    assert!(out.status.success(), "{}", text(&out));
    assert!(text(&out).contains("kinetic_energy"), "{}", text(&out));
    let out = bubbly(&[
        "plot",
        mcap.to_str().unwrap(),
        "--series",
        "kinetic_energy,dispersed_centroid_height",
        "--out",
        png.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out));
    assert_eq!(decode(&png).1, 40 + 2 * 220);
    let out = bubbly(&[
        "plot",
        mcap.to_str().unwrap(),
        "--series",
        "levels",
        "--out",
        png.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    assert!(
        text(&out).contains("no series `levels`") && text(&out).contains("kinetic_energy"),
        "{}",
        text(&out)
    );
    std::fs::remove_dir_all(&dir).ok();
}
