//! A stream built in memory: the same bytes as a [`super::StreamWriter`] file (a leading
//! `0x00`, then every frame encoded by [`wire::encode`]), opened with its header and sensor
//! frames and closed with the end frame's counts, for the runs that hand their stream to the
//! record as bytes.

use std::collections::BTreeMap;

use ringnet_core::wire::{
    self, Counts, EndOfStream, Frame, SensorCount, SensorInfo, StreamHeader, FORMAT_VERSION,
    MAX_FRAME,
};

use super::StreamError;

/// Stream bytes being written: the header and sensors are in, frames follow.
pub struct StreamBytes {
    bytes: Vec<u8>,
}

impl StreamBytes {
    /// A stream of the scenario `scenario_digest` and noise `seed`, with its header and one
    /// sensor frame per entry of `sensors`.
    pub fn open(
        scenario_digest: u64,
        seed: u64,
        sensors: &[SensorInfo],
    ) -> Result<Self, StreamError> {
        let mut s = StreamBytes {
            bytes: vec![wire::DELIMITER],
        };
        s.put(&Frame::Header(StreamHeader {
            version: FORMAT_VERSION,
            scenario_digest,
            seed,
            sensor_count: sensors.len() as u16,
        }))?;
        for info in sensors {
            s.put(&Frame::Sensor(info.clone()))?;
        }
        Ok(s)
    }

    /// Appends one frame.
    pub fn put(&mut self, f: &Frame) -> Result<(), StreamError> {
        let mut buf = [0u8; MAX_FRAME];
        let n = wire::encode(f, &mut buf).map_err(StreamError::Encode)?;
        self.bytes.extend_from_slice(&buf[..n]);
        Ok(())
    }

    /// Ends the stream with each sensor's frame count (by sensor id) and the model's state
    /// digest; returns the bytes.
    pub fn close(
        mut self,
        counts: &BTreeMap<u16, u32>,
        state_digest: u64,
    ) -> Result<Vec<u8>, StreamError> {
        let mut end = Counts::new();
        for (&sensor, &count) in counts {
            end.push(SensorCount { sensor, count })
                .map_err(|_| StreamError::TooManySensors(counts.len()))?;
        }
        self.put(&Frame::End(EndOfStream {
            counts: end,
            state_digest,
        }))?;
        Ok(self.bytes)
    }
}
