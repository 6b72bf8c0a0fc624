//! Reading and writing: scenario files (TOML / JSON), MovingAI maps, ROS map_server maps.
