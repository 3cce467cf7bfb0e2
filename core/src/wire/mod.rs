//! The wire format of instrument streams: postcard frames with COBS framing.
