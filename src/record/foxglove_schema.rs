//! JSON Schema texts (`jsonschema` encoding) of the Foxglove messages in [`super::foxglove`],
//! written from the field lists of Foxglove's schema reference. Foxglove picks its panels by
//! the schema *name*; the text documents the fields for readers that check it.

use serde_json::{json, Value};

fn number() -> Value {
    json!({"type": "number"})
}

fn object(title: &str, props: Value) -> Value {
    json!({"title": title, "type": "object", "properties": props})
}

fn time() -> Value {
    object(
        "time",
        json!({
            "sec": {"type": "integer", "minimum": 0},
            "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}
        }),
    )
}

fn vector3() -> Value {
    object(
        "foxglove.Vector3",
        json!({"x": number(), "y": number(), "z": number()}),
    )
}

fn quaternion() -> Value {
    object(
        "foxglove.Quaternion",
        json!({"x": number(), "y": number(), "z": number(), "w": number()}),
    )
}

fn pose() -> Value {
    object(
        "foxglove.Pose",
        json!({"position": vector3(), "orientation": quaternion()}),
    )
}

fn color() -> Value {
    object(
        "foxglove.Color",
        json!({"r": number(), "g": number(), "b": number(), "a": number()}),
    )
}

fn array(items: Value) -> Value {
    json!({"type": "array", "items": items})
}

/// `foxglove.LaserScan`.
pub fn laser_scan() -> String {
    object(
        "foxglove.LaserScan",
        json!({
            "timestamp": time(),
            "frame_id": {"type": "string"},
            "pose": pose(),
            "start_angle": number(),
            "end_angle": number(),
            "ranges": array(json!({"type": ["number", "null"]})),
            "intensities": array(number()),
        }),
    )
    .to_string()
}

/// `foxglove.FrameTransform`.
pub fn frame_transform() -> String {
    object(
        "foxglove.FrameTransform",
        json!({
            "timestamp": time(),
            "parent_frame_id": {"type": "string"},
            "child_frame_id": {"type": "string"},
            "translation": vector3(),
            "rotation": quaternion(),
        }),
    )
    .to_string()
}

/// `foxglove.PosesInFrame`.
pub fn poses_in_frame() -> String {
    object(
        "foxglove.PosesInFrame",
        json!({
            "timestamp": time(),
            "frame_id": {"type": "string"},
            "poses": array(pose()),
        }),
    )
    .to_string()
}

fn line_primitive() -> Value {
    object(
        "foxglove.LinePrimitive",
        json!({
            "type": {"type": "integer", "description": "0 LINE_STRIP, 1 LINE_LOOP, 2 LINE_LIST"},
            "pose": pose(),
            "thickness": number(),
            "scale_invariant": {"type": "boolean"},
            "points": array(vector3()),
            "color": color(),
            "colors": array(color()),
            "indices": array(json!({"type": "integer", "minimum": 0})),
        }),
    )
}

fn cylinder_primitive() -> Value {
    object(
        "foxglove.CylinderPrimitive",
        json!({
            "pose": pose(),
            "size": vector3(),
            "bottom_scale": number(),
            "top_scale": number(),
            "color": color(),
        }),
    )
}

fn scene_entity() -> Value {
    let any = array(json!({"type": "object"}));
    object(
        "foxglove.SceneEntity",
        json!({
            "timestamp": time(),
            "frame_id": {"type": "string"},
            "id": {"type": "string"},
            "lifetime": object("duration", json!({"sec": {"type": "integer"}, "nsec": {"type": "integer"}})),
            "frame_locked": {"type": "boolean"},
            "metadata": array(object("foxglove.KeyValuePair", json!({"key": {"type": "string"}, "value": {"type": "string"}}))),
            "arrows": any,
            "cubes": any,
            "spheres": any,
            "cylinders": array(cylinder_primitive()),
            "lines": array(line_primitive()),
            "triangles": any,
            "texts": any,
            "models": any,
        }),
    )
}

/// `foxglove.SceneUpdate`.
pub fn scene_update() -> String {
    let deletion = object(
        "foxglove.SceneEntityDeletion",
        json!({
            "timestamp": time(),
            "type": {"type": "integer", "description": "0 MATCHING_ID, 1 ALL"},
            "id": {"type": "string"},
        }),
    );
    object(
        "foxglove.SceneUpdate",
        json!({"deletions": array(deletion), "entities": array(scene_entity())}),
    )
    .to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schemas_are_objects_titled_with_their_names() {
        for (name, text) in [
            ("foxglove.LaserScan", laser_scan()),
            ("foxglove.FrameTransform", frame_transform()),
            ("foxglove.PosesInFrame", poses_in_frame()),
            ("foxglove.SceneUpdate", scene_update()),
        ] {
            let v: Value = serde_json::from_str(&text).unwrap();
            assert_eq!(v["title"], name);
            assert_eq!(v["type"], "object");
        }
    }
}
