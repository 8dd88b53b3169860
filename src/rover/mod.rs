//! What a vehicle makes of a path: the six-wheel rover model, its kinematics and a
//! tracked simulation. Not built yet (issue "The rover"); jobs that ask for
//! `simulate` are refused with a clear 422 until it is.
