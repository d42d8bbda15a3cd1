//! The sensor on the plate: the virtual AR10 IMU ([`imu`]: its preset and `[sensor]`,
//! the sensor model read from the simulated plate motion, and the DAQ that records it).

pub mod imu;
pub mod preset;
