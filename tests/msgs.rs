//! The Rust message mirrors against the `.msg` files, type hashes against published ones,
//! CDR round trips and the schema texts.

use bubbly::msgs::types::*;
use bubbly::msgs::{RosMessage, parse_fields};

/// Checks a mirror's fields against its `.msg`, parsed from the file itself.
fn check_fields<M: RosMessage>() {
    let def = M::DEFINITION;
    let package = def.name.split('/').next().unwrap();
    let parsed = parse_fields(def.text, package).unwrap();
    let rust = M::fields();
    let parsed: Vec<(String, String)> = parsed
        .iter()
        .map(|f| (f.name.clone(), f.type_text()))
        .collect();
    let rust: Vec<(String, String)> = rust
        .iter()
        .map(|(n, t)| (n.to_string(), t.clone()))
        .collect();
    assert_eq!(
        rust,
        parsed,
        "{} mirrors its .msg field for field",
        M::TYPE_NAME
    );
}

#[test]
fn bubbly_msgs_match_their_msg_files() {
    // Read from msgs/msg/ at test time too, so the check covers the files on disk.
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("msgs/msg");
    let mut on_disk: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| {
            e.unwrap()
                .file_name()
                .to_string_lossy()
                .trim_end_matches(".msg")
                .to_string()
        })
        .collect();
    on_disk.sort();
    let mirrored = [
        (BodyEvent::TYPE_NAME, BodyEvent::DEFINITION.text),
        (Contour::TYPE_NAME, Contour::DEFINITION.text),
        (Contours::TYPE_NAME, Contours::DEFINITION.text),
        (HeaterCommand::TYPE_NAME, HeaterCommand::DEFINITION.text),
        (HeaterZone::TYPE_NAME, HeaterZone::DEFINITION.text),
        (InflowCommand::TYPE_NAME, InflowCommand::DEFINITION.text),
        (InletFlow::TYPE_NAME, InletFlow::DEFINITION.text),
        (OutletCommand::TYPE_NAME, OutletCommand::DEFINITION.text),
        (OutletFlow::TYPE_NAME, OutletFlow::DEFINITION.text),
        (
            SeparatorMetrics::TYPE_NAME,
            SeparatorMetrics::DEFINITION.text,
        ),
        (SolverStatus::TYPE_NAME, SolverStatus::DEFINITION.text),
        (StepRequest::TYPE_NAME, StepRequest::DEFINITION.text),
    ];
    let names: Vec<String> = mirrored
        .iter()
        .map(|(n, _)| n.rsplit('/').next().unwrap().to_string())
        .collect();
    assert_eq!(on_disk, names, "every msgs/msg file has a Rust mirror");
    for (name, text) in mirrored {
        let short = name.rsplit('/').next().unwrap();
        let file = std::fs::read_to_string(dir.join(format!("{short}.msg"))).unwrap();
        assert_eq!(file, text, "{name}: the embedded definition is the file");
    }
    let cmake = std::fs::read_to_string(dir.join("../CMakeLists.txt")).unwrap();
    for short in &names {
        assert!(
            cmake.contains(&format!("\"msg/{short}.msg\"")),
            "CMakeLists.txt lists {short}"
        );
    }
    check_fields::<BodyEvent>();
    check_fields::<Contour>();
    check_fields::<Contours>();
    check_fields::<HeaterCommand>();
    check_fields::<HeaterZone>();
    check_fields::<InflowCommand>();
    check_fields::<InletFlow>();
    check_fields::<OutletCommand>();
    check_fields::<OutletFlow>();
    check_fields::<SeparatorMetrics>();
    check_fields::<SolverStatus>();
    check_fields::<StepRequest>();
}

#[test]
fn standard_mirrors_match_their_definitions() {
    check_fields::<Time>();
    check_fields::<Duration>();
    check_fields::<Header>();
    check_fields::<ColorRgba>();
    check_fields::<Clock>();
    check_fields::<Point>();
    check_fields::<Vector3>();
    check_fields::<Quaternion>();
    check_fields::<Pose>();
    check_fields::<PointField>();
    check_fields::<PointCloud2>();
    check_fields::<CompressedImage>();
    check_fields::<UvCoordinate>();
    check_fields::<MeshFile>();
    check_fields::<Marker>();
    check_fields::<MarkerArray>();
    check_fields::<RosString>();
}

#[test]
fn type_hashes_match_published_jazzy_hashes() {
    // From rosidl-generated code of ROS 2 Jazzy (and the rmw_zenoh design document for String).
    let published = [
        (
            RosString::type_hash(),
            "df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18",
        ),
        (
            Header::type_hash(),
            "f49fb3ae2cf070f793645ff749683ac6b06203e41c891e17701b1cb597ce6a01",
        ),
        (
            ColorRgba::type_hash(),
            "77a7a5b9ae477306097665106e0413ba74440245b1f3d0c6d6405fe5c7813fe8",
        ),
        (
            Time::type_hash(),
            "b106235e25a4c5ed35098aa0a61a3ee9c9b18d197f398b0e4206cea9acf9c197",
        ),
        (
            Duration::type_hash(),
            "e8d009f659816f758b75334ee1a9ca5b5c0b859843261f14c7f937349599d93b",
        ),
        (
            Clock::type_hash(),
            "692f7a66e93a3c83e71765d033b60349ba68023a8c689a79e48078bcb5c58564",
        ),
        (
            PointCloud2::type_hash(),
            "9198cabf7da3796ae6fe19c4cb3bdd3525492988c70522628af5daa124bae2b5",
        ),
        (
            PointField::type_hash(),
            "5c6a4750728c2bcfbbf7037225b20b02d4429634732146b742dee1726637ef01",
        ),
        (
            CompressedImage::type_hash(),
            "15640771531571185e2efc8a100baf923961a4d15d5569652e6cb6691e8e371a",
        ),
        (
            Point::type_hash(),
            "6963084842a9b04494d6b2941d11444708d892da2f4b09843b9c43f42a7f6881",
        ),
        (
            Pose::type_hash(),
            "d501954e9476cea2996984e812054b68026ae0bfae789d9a10b23daf35cc90fa",
        ),
        (
            Quaternion::type_hash(),
            "8a765f66778c8ff7c8ab94afcc590a2ed5325a1d9a076ffff38fbce36f458684",
        ),
        (
            Vector3::type_hash(),
            "cc12fe83e4c02719f1ce8070bfd14aecd40f75a96696a67a2a1f37f7dbb0765d",
        ),
        (
            Marker::type_hash(),
            "45b13ccf791f225962bf74e746f9644518855d783a6f42ba0cc14fde2b4f3ce0",
        ),
        (
            MarkerArray::type_hash(),
            "86cb8800b6fb05b5eff1abd7a56f62a5641d3ae9a1c29e78e67e704f1d067dcf",
        ),
        (
            UvCoordinate::type_hash(),
            "f27f7ed21fe360c6066944f856b801a0c0d1e94e815b6886444b42d90b196a26",
        ),
        (
            MeshFile::type_hash(),
            "7710ece15a148fb7c9b546364cfb215bb06098087bd6394fe5b73a493508f8c4",
        ),
    ];
    for (ours, theirs) in published {
        assert_eq!(ours, format!("RIHS01_{theirs}"));
    }
    // Our own types hash without error and differently from each other.
    let own = [
        BodyEvent::type_hash(),
        Contours::type_hash(),
        SeparatorMetrics::type_hash(),
        SolverStatus::type_hash(),
        HeaterCommand::type_hash(),
        HeaterZone::type_hash(),
        InflowCommand::type_hash(),
        InletFlow::type_hash(),
        OutletCommand::type_hash(),
        OutletFlow::type_hash(),
        StepRequest::type_hash(),
    ];
    for (k, a) in own.iter().enumerate() {
        assert!(a.starts_with("RIHS01_") && a.len() == 71);
        assert!(own[k + 1..].iter().all(|b| b != a));
    }
}

#[test]
fn cdr_round_trips_and_known_bytes() {
    let header = Header {
        stamp: Time { sec: 3, nanosec: 7 },
        frame_id: "map".into(),
    };
    let cmd = HeaterCommand {
        header: header.clone(),
        zone: "bottom".into(),
        temperature: 350.0,
        ramp_rate: 2.5,
    };
    let bytes = cmd.to_cdr();
    // Encapsulation 4, then: stamp 8, "map" 4+4, "bottom" 4+7, pad 5 to offset 32, 2 × f64.
    assert_eq!(&bytes[..4], &[0, 1, 0, 0]);
    assert_eq!(bytes.len(), 4 + 8 + 8 + 11 + 5 + 16);
    assert_eq!(&bytes[4 + 32..4 + 40], &350.0f64.to_le_bytes());
    assert_eq!(HeaterCommand::from_cdr(&bytes).unwrap(), cmd);
    let event = BodyEvent {
        header: header.clone(),
        kind: "coalescence".into(),
        phase: "inner".into(),
        before: vec![1, 2],
        after: vec![1],
    };
    let bytes = event.to_cdr();
    // Stamp 8, "map" 4+4, "coalescence" 4+12, "inner" 4+6, pad 2 to offset 44, then the id
    // sequences: 4 + 2 × 4 and 4 + 4.
    assert_eq!(bytes.len(), 4 + 44 + 12 + 8);
    assert_eq!(
        &bytes[4 + 44..4 + 56],
        &[2, 0, 0, 0, 1, 0, 0, 0, 2, 0, 0, 0]
    );
    assert_eq!(BodyEvent::from_cdr(&bytes).unwrap(), event);
    let markers = MarkerArray {
        markers: vec![Marker {
            header,
            r#type: Marker::LINE_STRIP,
            points: vec![
                Point {
                    x: 1.0,
                    y: 2.0,
                    z: 0.0
                };
                3
            ],
            ..Default::default()
        }],
    };
    assert_eq!(MarkerArray::from_cdr(&markers.to_cdr()).unwrap(), markers);
    // Truncated input is an error, not a panic.
    let b = markers.to_cdr();
    for cut in [3, 10, b.len() / 2, b.len() - 1] {
        assert!(MarkerArray::from_cdr(&b[..cut]).is_err());
    }
}

#[test]
fn schema_texts_inline_dependencies_once() {
    let s = PointCloud2::schema_text();
    assert!(s.starts_with("std_msgs/Header header"));
    for dep in [
        "MSG: std_msgs/Header",
        "MSG: builtin_interfaces/Time",
        "MSG: sensor_msgs/PointField",
    ] {
        assert_eq!(s.matches(dep).count(), 1, "{dep} in\n{s}");
    }
    let c = Contours::schema_text();
    assert!(c.contains("MSG: bubbly_msgs/Contour") && c.contains("MSG: geometry_msgs/Point"));
    assert_eq!(
        Contours::dds_type_name(),
        "bubbly_msgs::msg::dds_::Contours_"
    );
}
