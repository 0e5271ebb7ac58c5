//! config/default.toml lists every key of the perception, LiDAR, simulator and link sections
//! (missing keys would silently take their defaults, so equality alone does not show it).

use morphoplan::config::Config;

#[test]
fn default_toml_spells_out_every_perception_lidar_sim_and_link_key() {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/config/default.toml"))
        .unwrap();
    let file: toml::Table = toml::from_str(&text).unwrap();
    let built_in: toml::Table =
        toml::from_str(&toml::to_string(&Config::default()).unwrap()).unwrap();
    for section in ["perception", "lidar", "sim", "link"] {
        let keys = |t: &toml::Table| {
            let mut k: Vec<String> = t[section].as_table().unwrap().keys().cloned().collect();
            k.sort();
            k
        };
        assert_eq!(keys(&file), keys(&built_in), "[{section}]");
    }
}
