//! Hardware-in-the-loop host side (paced streaming of instrument frames to firmware).
