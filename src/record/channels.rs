//! The channels of a flight record, and one planner cycle encoded as messages on them.
//!
//! [`CycleEncoder::cycle`] turns a cycle into `(channel, bytes)` pairs; the recorder writes
//! them to an MCAP file and a live view can serve the very same messages (each
//! [`Channel`] says its topic, schema name, schema encoding and message encoding, and
//! [`Channel::schema`] gives the schema text to advertise).

use super::cdr::{self, LaserScanInfo};
use super::foxglove_schema as fs;
use super::scene;
use super::topic;
use super::types::{schema, PlanRecord, SegmentsRecord, SetpointRecord, StateRecord};
use crate::config::Config;
use crate::model::VehicleParams;
use crate::perception::Scan;
use crate::pipeline::Cycle;
use serde::Serialize;

/// A channel of the flight record.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Channel {
    /// The exact revolution (`morphoplan_msgs/msg/Scan`, CDR): what replay reads.
    Scan,
    /// `sensor_msgs/msg/LaserScan` (CDR) for ROS tools.
    RosLaserScan,
    /// `foxglove.LaserScan` (JSON).
    LaserScan,
    /// The vehicle state (JSON).
    State,
    /// The segments (JSON).
    Segments,
    /// The plan (JSON).
    Plan,
    /// The setpoint (JSON).
    Setpoint,
    /// `foxglove.FrameTransform`: map → ned, ned → body, body → lidar.
    Tf,
    /// `foxglove.SceneUpdate` of the segments.
    SegmentsScene,
    /// `foxglove.SceneUpdate` of the footprint at the state.
    FootprintScene,
    /// `foxglove.SceneUpdate` of footprints along the plan.
    PlanFootprintScene,
    /// `foxglove.PosesInFrame` of the plan's nodes.
    PlanPoses,
}

/// What a viewer needs to know of a channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ChannelDef {
    /// The topic.
    pub topic: &'static str,
    /// The schema's name (`foxglove.LaserScan`, `sensor_msgs/msg/LaserScan` …).
    pub schema_name: &'static str,
    /// How the schema is written (`jsonschema`, `ros2msg`).
    pub schema_encoding: &'static str,
    /// How messages are encoded (`json`, `cdr`).
    pub message_encoding: &'static str,
}

const fn json(topic: &'static str, schema_name: &'static str) -> ChannelDef {
    ChannelDef {
        topic,
        schema_name,
        schema_encoding: "jsonschema",
        message_encoding: "json",
    }
}

const fn ros2(topic: &'static str, schema_name: &'static str) -> ChannelDef {
    ChannelDef {
        topic,
        schema_name,
        schema_encoding: "ros2msg",
        message_encoding: "cdr",
    }
}

impl Channel {
    /// Every channel, in the order the recorder declares them.
    pub const ALL: [Channel; 12] = [
        Channel::Scan,
        Channel::RosLaserScan,
        Channel::LaserScan,
        Channel::State,
        Channel::Segments,
        Channel::Plan,
        Channel::Setpoint,
        Channel::Tf,
        Channel::SegmentsScene,
        Channel::FootprintScene,
        Channel::PlanFootprintScene,
        Channel::PlanPoses,
    ];

    /// The channel's topic, schema and encodings.
    pub fn def(self) -> ChannelDef {
        match self {
            Channel::Scan => ros2(topic::SCAN, "morphoplan_msgs/msg/Scan"),
            Channel::RosLaserScan => ros2(topic::LASER_SCAN, "sensor_msgs/msg/LaserScan"),
            Channel::LaserScan => json(topic::FOXGLOVE_SCAN, "foxglove.LaserScan"),
            Channel::State => json(topic::STATE, "morphoplan.StateRecord"),
            Channel::Segments => json(topic::SEGMENTS, "morphoplan.SegmentsRecord"),
            Channel::Plan => json(topic::PLAN, "morphoplan.PlanRecord"),
            Channel::Setpoint => json(topic::SETPOINT, "morphoplan.SetpointRecord"),
            Channel::Tf => json(topic::TF, "foxglove.FrameTransform"),
            Channel::SegmentsScene => json(topic::SEGMENTS_SCENE, "foxglove.SceneUpdate"),
            Channel::FootprintScene => json(topic::FOOTPRINT_SCENE, "foxglove.SceneUpdate"),
            Channel::PlanFootprintScene => {
                json(topic::PLAN_FOOTPRINT_SCENE, "foxglove.SceneUpdate")
            }
            Channel::PlanPoses => json(topic::PLAN_POSES, "foxglove.PosesInFrame"),
        }
    }

    /// The schema text in the channel's schema encoding.
    pub fn schema(self) -> String {
        match self {
            Channel::Scan => cdr::SCAN_SCHEMA.into(),
            Channel::RosLaserScan => cdr::LASER_SCAN_SCHEMA.into(),
            Channel::LaserScan => fs::laser_scan(),
            Channel::State => schema::state(),
            Channel::Segments => schema::segments(),
            Channel::Plan => schema::plan(),
            Channel::Setpoint => schema::setpoint(),
            Channel::Tf => fs::frame_transform(),
            Channel::SegmentsScene | Channel::FootprintScene | Channel::PlanFootprintScene => {
                fs::scene_update()
            }
            Channel::PlanPoses => fs::poses_in_frame(),
        }
    }
}

/// One message: its channel and encoded bytes.
#[derive(Debug, Clone, PartialEq)]
pub struct Message {
    /// The channel it goes on.
    pub channel: Channel,
    /// The encoded message.
    pub data: Vec<u8>,
}

fn to_json<T: Serialize>(channel: Channel, v: &T) -> Message {
    // The records hold numbers, strings and arrays only: serialization cannot fail (a
    // non-finite float becomes `null`).
    let data = serde_json::to_vec(v).unwrap_or_default();
    Message { channel, data }
}

/// Encodes records as messages; holds what the Foxglove views need from the config.
#[derive(Debug, Clone)]
pub struct CycleEncoder {
    prm: VehicleParams,
    mount_offset_m: [f64; 3],
    scan_info: LaserScanInfo,
}

impl CycleEncoder {
    /// An encoder for `cfg`'s vehicle and LiDAR mount.
    pub fn new(cfg: &Config) -> Self {
        let l = &cfg.lidar;
        Self {
            prm: VehicleParams::from(&cfg.vehicle),
            mount_offset_m: l.mount_offset_m,
            scan_info: LaserScanInfo {
                range_min_m: l.range_min_m,
                range_max_m: l.range_max_m,
                scan_time_s: 1.0 / l.rate_hz,
            },
        }
    }

    /// Every message of one planner cycle: scan, state, segments, the plan (when the planner
    /// accepted the input) and the setpoint, each with its Foxglove views.
    pub fn cycle(&self, e: &Cycle) -> Vec<Message> {
        let state = StateRecord::from_state(e.t_s, &e.state);
        let segments = SegmentsRecord {
            t_s: e.scan.stamp_s,
            segments: e.segments.clone(),
        };
        let mut out = self.scan(&e.scan);
        out.extend(self.state(&state));
        out.extend(self.segments(&segments, state.position_ned_m[2]));
        if let Ok(o) = &e.output {
            out.extend(self.plan(&PlanRecord::from_output(o)));
        }
        out.push(self.setpoint(&SetpointRecord::from_setpoint(e.t_s, &e.setpoint)));
        out
    }

    /// The exact scan, the ROS 2 LaserScan and the Foxglove LaserScan.
    pub fn scan(&self, scan: &Scan) -> Vec<Message> {
        vec![
            Message {
                channel: Channel::Scan,
                data: cdr::encode_scan(scan),
            },
            Message {
                channel: Channel::RosLaserScan,
                data: cdr::encode_laser_scan(scan, &self.scan_info),
            },
            to_json(
                Channel::LaserScan,
                &scene::laser_scan(scan, &self.scan_info),
            ),
        ]
    }

    /// The state, the frames it places, and the footprint at it.
    pub fn state(&self, s: &StateRecord) -> Vec<Message> {
        vec![
            to_json(Channel::State, s),
            to_json(Channel::Tf, &scene::map_to_ned(s.t_s)),
            to_json(Channel::Tf, &scene::ned_to_body(s)),
            to_json(
                Channel::Tf,
                &scene::body_to_lidar(s.t_s, self.mount_offset_m),
            ),
            to_json(Channel::FootprintScene, &scene::footprint(&self.prm, s)),
        ]
    }

    /// The segments and their scene at the scan's altitude (`z_m`, NED down).
    pub fn segments(&self, s: &SegmentsRecord, z_m: f64) -> Vec<Message> {
        vec![
            to_json(Channel::Segments, s),
            to_json(Channel::SegmentsScene, &scene::segments(s, z_m)),
        ]
    }

    /// The plan, its poses and the footprints along it.
    pub fn plan(&self, p: &PlanRecord) -> Vec<Message> {
        vec![
            to_json(Channel::Plan, p),
            to_json(Channel::PlanPoses, &scene::plan_poses(p)),
            to_json(
                Channel::PlanFootprintScene,
                &scene::plan_footprints(&self.prm, p),
            ),
        ]
    }

    /// The setpoint.
    pub fn setpoint(&self, s: &SetpointRecord) -> Message {
        to_json(Channel::Setpoint, s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashSet;

    #[test]
    fn topics_are_unique_and_schemas_are_well_known_where_one_exists() {
        let topics: HashSet<_> = Channel::ALL.iter().map(|c| c.def().topic).collect();
        assert_eq!(topics.len(), Channel::ALL.len());
        for c in Channel::ALL {
            let d = c.def();
            if d.message_encoding == "json" {
                let v: serde_json::Value = serde_json::from_str(&c.schema()).unwrap();
                assert_eq!(v["title"], d.schema_name, "{c:?}");
            }
        }
    }
}
