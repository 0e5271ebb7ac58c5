use super::*;

#[test]
fn parses_every_scheme() {
    let p = |s: &str| s.parse::<LidarSource>().unwrap();
    assert_eq!(
        p("rplidar:/dev/ttyUSB0"),
        LidarSource::Rplidar {
            path: "/dev/ttyUSB0".into(),
            baud: None
        }
    );
    assert_eq!(
        p("rplidar:/dev/ttyUSB0:256000"),
        LidarSource::Rplidar {
            path: "/dev/ttyUSB0".into(),
            baud: Some(256_000)
        }
    );
    assert_eq!(
        p("rplidar-capture:a.bin"),
        LidarSource::RplidarCapture("a.bin".into())
    );
    assert_eq!(p("replay:f.mcap"), LidarSource::Replay("f.mcap".into()));
    assert_eq!(p("csv:s.csv"), LidarSource::Csv("s.csv".into()));
    assert_eq!(
        p("ld19:/dev/ttyS1"),
        LidarSource::Ld19 {
            path: "/dev/ttyS1".into(),
            baud: None
        }
    );
}

#[test]
fn bad_strings_say_what_is_wrong() {
    let e = |s: &str| s.parse::<LidarSource>().unwrap_err().to_string();
    assert!(
        e("/dev/ttyUSB0").contains("no scheme"),
        "{}",
        e("/dev/ttyUSB0")
    );
    assert!(e("lidar:/dev/x").contains("unknown scheme \"lidar\""));
    assert!(e("csv:").contains("empty path"));
    assert!(e("rplidar:/dev/ttyUSB0:1200").contains("baud 1200 is outside"));
    assert!(e("rplidar::115200").contains("empty device path"));
}

#[test]
fn ld19_strings_take_the_same_baud_and_path_rules() {
    // GIVEN the rplidar: and ld19: schemes share one serial-option parser
    let e = |s: &str| s.parse::<LidarSource>().unwrap_err().to_string();
    // WHEN an ld19: string names a baud THEN it is read as rplidar:'s is
    assert_eq!(
        "ld19:/dev/ttyS1:115200".parse::<LidarSource>().unwrap(),
        LidarSource::Ld19 {
            path: "/dev/ttyS1".into(),
            baud: Some(115_200)
        }
    );
    // AND a last `:` part that is not all digits stays in the path
    assert_eq!(
        "ld19:/dev/serial/by-id/usb-LD:port0"
            .parse::<LidarSource>()
            .unwrap(),
        LidarSource::Ld19 {
            path: "/dev/serial/by-id/usb-LD:port0".into(),
            baud: None
        }
    );
    assert!(e("ld19:/dev/ttyS1:1200").contains("baud 1200 is outside"));
    assert!(e("ld19:/dev/ttyS1:99999999999").contains("baud \"99999999999\" is out of range"));
    assert!(e("ld19::230400").contains("empty device path"));
}

#[test]
fn mount_flip_then_yaw() {
    let mut s = Scan {
        angles_rad: vec![0.5],
        ranges_m: vec![1.0],
        ..Scan::default()
    };
    let cfg = LidarConfig {
        flip: true,
        mount_yaw_deg: 90.0,
        ..LidarConfig::default()
    };
    to_body_frame(&mut s, &cfg);
    assert!((s.angles_rad[0] - (std::f64::consts::FRAC_PI_2 - 0.5)).abs() < 1e-12);
}
