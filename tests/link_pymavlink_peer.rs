//! An independent decoder reads the bytes the link sends: pymavlink's generated common dialect
//! (tests/peers/mavlink_decoder.py, strict CRC checks) decodes what the offboard state machine
//! emits through a whole OFFBOARD/arm sequence, and the fields are checked against
//! the MAVLink common dialect and our conventions. Skipped with a note when python3 with
//! pymavlink is missing (`pip install -r hil/requirements.txt`); fails instead when `CI` is set.

#[path = "common/peer.rs"]
mod peer;

#[path = "support/script.rs"]
mod script;

use morphoplan::link::codec::{self, Framer};
use morphoplan::link::Offboard;
use script::*;
use serde_json::Value;
use std::io::Write;
use std::process::{Command, Stdio};

/// The link's output through a whole opted-in sequence against a scripted autopilot: the
/// stream, OFFBOARD, ARM, a plan flown with the joint folding, then a stale-scan hold.
fn link_bytes() -> (Vec<u8>, usize) {
    let mut link = Offboard::new(&cfg(true, true));
    let mut framer = Framer::new(1, codec::COMPANION_COMPONENT_ID);
    let mut s = Script::new();
    s.run(&mut link, 2.0);
    s.main_mode = codec::PX4_MAIN_MODE_OFFBOARD;
    s.run(&mut link, 1.2);
    s.armed = true;
    take_off(&mut link, &mut s);
    let mut plan = plan_from(s.t, [1.5, -2.0, -1.2]);
    for (k, x) in plan.x.iter_mut().enumerate() {
        x[morphoplan::model::ix::ALPHA] = 1.2;
        x[morphoplan::model::ix::YAW] = 0.4;
        x[morphoplan::model::ix::VE] = 0.1 * (k as f64 / 25.0);
    }
    link.offer_plan(&plan);
    s.run(&mut link, 2.0);
    s.scans = false;
    s.run(&mut link, 1.0);
    // The exit: in OFFBOARD, a STATUSTEXT and DO_SET_MODE AUTO.LOITER.
    let release = link.release(s.t);
    assert_eq!(release.len(), 2);
    let mut bytes = Vec::new();
    for m in s.sent.iter().map(|(_, m)| m).chain(&release) {
        bytes.extend(framer.frame(m));
    }
    (bytes, s.sent.len() + release.len())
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
                    187 => assert_eq!(p[1..], [0.0; 5]), // DO_SET_ACTUATOR
                    // DO_SET_MODE custom: OFFBOARD, or AUTO.LOITER on exit.
                    176 => assert!(p[..3] == [1.0, 6.0, 0.0] || p[..3] == [1.0, 4.0, 3.0]),
                    400 => assert_eq!(p[..2], [1.0, 0.0]), // ARM, not forced
                    c => panic!("unexpected command {c}"),
                }
            }
            "STATUSTEXT" => {
                let text = m["text"].as_str().expect("text");
                assert!(text.starts_with("morphoplan: "), "{text}");
                assert!(f(m, "severity") <= 6.0, "{m}");
            }
            other => panic!("unexpected message {other}"),
        }
        *seen.entry(name).or_default() += 1;
    }
    assert!(
        seen["HEARTBEAT"] >= 6
            && seen["SET_POSITION_TARGET_LOCAL_NED"] > 150
            && seen["STATUSTEXT"] >= 2,
        "{seen:?}"
    );
    // A setpoint of the plan (flown 0.5 s in, sampled 0.35 s ahead): yaw = ψ + α/2 = 0.4 +
    // 0.6, velocity 1 m/s north, and the feed-forward of the east velocity's slope.
    let sp = msgs
        .iter()
        .filter(|m| m["mavpackettype"] == "SET_POSITION_TARGET_LOCAL_NED")
        .find(|m| f(m, "vx") == 1.0 && f(m, "x") > 1.9)
        .expect("a plan setpoint");
    let near = |k: &str, want: f64| assert!((f(sp, k) - want).abs() < 1e-5, "{k} {sp}");
    for (k, want) in [
        ("y", -2.0),
        ("z", -1.2),
        ("vx", 1.0),
        ("afx", 0.0),
        ("yaw", 1.0),
    ] {
        near(k, want);
    }
    assert!((f(sp, "afy") - 0.04).abs() < 1e-4, "{sp}");
    // The last setpoint: the hold, at rest.
    let last = msgs
        .iter()
        .rev()
        .find(|m| m["mavpackettype"] == "SET_POSITION_TARGET_LOCAL_NED")
        .expect("a setpoint");
    assert_eq!([f(last, "vx"), f(last, "vy"), f(last, "afx")], [0.0; 3]);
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
