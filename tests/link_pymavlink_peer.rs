//! An independent decoder reads the bytes the link sends: pymavlink's generated common dialect
//! (tests/peers/mavlink_decoder.py, strict CRC checks) decodes what the offboard state machine
//! emits through a whole OFFBOARD/arm sequence, and the fields are checked against
//! DESIGN.md §9. Skipped with a note when python3 with pymavlink is missing
//! (`pip install -r hil/requirements.txt`); fails instead when `CI` is set.

#[path = "common/peer.rs"]
mod peer;

use morphoplan::config::Config;
use morphoplan::link::codec::{self, Framer, MavHeader};
use morphoplan::link::{Offboard, Phase, Setpoint};
use serde_json::Value;
use std::io::Write;
use std::process::{Command, Stdio};

/// The link's output over 6 s against a scripted autopilot already in OFFBOARD and armed.
fn link_bytes() -> (Vec<u8>, usize) {
    let mut link = Offboard::new(&Config::default());
    let mut framer = Framer::new(1, codec::COMPANION_COMPONENT_ID);
    let h = MavHeader {
        system_id: 1,
        component_id: 1,
        sequence: 0,
    };
    let (mut bytes, mut n) = (Vec::new(), 0);
    for k in 0..600 {
        let t = k as f64 * 0.01;
        if k % 50 == 0 {
            let hb = codec::autopilot_heartbeat(codec::px4_custom_mode(6, 0), k >= 250);
            link.handle(&h, &hb, t);
        }
        link.handle(&h, &codec::local_position(0, [1.0, 2.0, -1.5], [0.0; 3]), t);
        link.handle(&h, &codec::attitude(0, [0.0, 0.0, 0.2], [0.0; 3]), t);
        if link.phase() == Phase::Active {
            link.set_setpoint(Setpoint {
                p_ned_m: [1.5, -2.0, -1.2],
                v_ned_mps: [0.2, 0.1, -0.05],
                a_ned_mps2: [0.3, -0.2, 0.1],
                yaw_rad: 0.4,
                joint_rad: 1.2,
            });
        }
        for m in link.poll(t) {
            bytes.extend(framer.frame(&m));
            n += 1;
        }
    }
    assert_eq!(link.phase(), Phase::Active);
    (bytes, n)
}

fn f(v: &Value, k: &str) -> f64 {
    v[k].as_f64().unwrap_or_else(|| panic!("{k} in {v}"))
}

#[test]
fn pymavlink_decodes_every_message_we_send() {
    let have = Command::new("python3")
        .args(["-c", "import pymavlink.dialects.v20.common"])
        .status()
        .is_ok_and(|s| s.success());
    if !have {
        peer::missing("python3 with pymavlink");
        return;
    }
    let (bytes, n) = link_bytes();
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/peers/mavlink_decoder.py"
    );
    let mut child = Command::new("python3")
        .arg(script)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("python3");
    child
        .stdin
        .take()
        .expect("stdin")
        .write_all(&bytes)
        .expect("write");
    let out = child.wait_with_output().expect("python3");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let msgs: Vec<Value> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).expect("json"))
        .collect();
    let (end, msgs) = msgs.split_last().expect("END line");
    assert_eq!(
        end["count"].as_u64(),
        Some(n as u64),
        "pymavlink decoded a different count"
    );
    assert_eq!(end["bytes"].as_u64(), Some(bytes.len() as u64));
    let mut seen = std::collections::BTreeMap::<String, usize>::new();
    for m in msgs {
        assert_eq!(
            (m["srcSystem"].as_u64(), m["srcComponent"].as_u64()),
            (Some(1), Some(191))
        );
        let name = m["mavpackettype"].as_str().expect("name").to_string();
        match name.as_str() {
            "HEARTBEAT" => {
                // MAV_TYPE_ONBOARD_CONTROLLER 18, MAV_AUTOPILOT_INVALID 8, MAV_STATE_ACTIVE 4.
                assert_eq!(
                    [f(m, "type"), f(m, "autopilot"), f(m, "base_mode")],
                    [18.0, 8.0, 0.0]
                );
                assert_eq!([f(m, "system_status"), f(m, "mavlink_version")], [4.0, 3.0]);
            }
            "SET_POSITION_TARGET_LOCAL_NED" => {
                assert_eq!(f(m, "type_mask"), 2048.0);
                assert_eq!(f(m, "coordinate_frame"), 1.0, "MAV_FRAME_LOCAL_NED");
                assert_eq!(
                    [f(m, "target_system"), f(m, "target_component")],
                    [1.0, 1.0]
                );
            }
            "COMMAND_LONG" => {
                assert_eq!(
                    [f(m, "target_system"), f(m, "target_component")],
                    [1.0, 1.0]
                );
                assert_eq!(f(m, "param7"), 0.0);
                let p: Vec<f64> = (1..=6).map(|i| f(m, &format!("param{i}"))).collect();
                match f(m, "command") as u32 {
                    187 => assert_eq!(p[1..], [0.0; 5]),        // DO_SET_ACTUATOR
                    176 => assert_eq!(p[..3], [1.0, 6.0, 0.0]), // DO_SET_MODE custom, OFFBOARD
                    400 => assert_eq!(p[..2], [1.0, 0.0]),      // ARM, not forced
                    c => panic!("unexpected command {c}"),
                }
            }
            other => panic!("unexpected message {other}"),
        }
        *seen.entry(name).or_default() += 1;
    }
    assert!(
        seen["HEARTBEAT"] >= 6 && seen["SET_POSITION_TARGET_LOCAL_NED"] > 150,
        "{seen:?}"
    );
    // The last setpoint: the active plan's, yaw = ψ + α/2 = 0.4 + 0.6.
    let sp = msgs
        .iter()
        .rev()
        .find(|m| m["mavpackettype"] == "SET_POSITION_TARGET_LOCAL_NED")
        .expect("a setpoint");
    let near = |k: &str, want: f64| assert!((f(sp, k) - want).abs() < 1e-6, "{k} {sp}");
    for (k, want) in [
        ("x", 1.5),
        ("y", -2.0),
        ("z", -1.2),
        ("vx", 0.2),
        ("vy", 0.1),
        ("vz", -0.05),
    ] {
        near(k, want);
    }
    for (k, want) in [("afx", 0.3), ("afy", -0.2), ("afz", 0.1), ("yaw", 1.0)] {
        near(k, want);
    }
    // The last DO_SET_ACTUATOR: α 1.2 → 1.2/(π/4) − 1.
    let act = msgs
        .iter()
        .rev()
        .find(|m| m["mavpackettype"] == "COMMAND_LONG" && f(m, "command") == 187.0)
        .expect("an actuator command");
    assert!(
        (f(act, "param1") - (1.2 / std::f64::consts::FRAC_PI_4 - 1.0)).abs() < 1e-6,
        "{act}"
    );
}
