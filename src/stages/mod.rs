//! The stages of the compensation chain, one module each, in chain order.
//!
//! Sign conventions shared by every stage: positive torque drives the vehicle (traction),
//! coasting torques are negative; losses are positive numbers the engine side must supply,
//! when driving and when coasting alike, so compensating a loss always *adds* it on the
//! way back from the wheels to the crankshaft. Each inertia term is `J·α` with `α` the
//! acceleration of the shaft the inertia is referred to: accelerating an inertia takes
//! torque from the engine side.
//!
//! Stages 1 (filtering) and 2 (accelerations) are signal processing, in [`crate::signal`].

pub mod conditioning;
pub mod converter;
pub mod converter_inertia;
pub mod engine_inertia;
pub mod final_drive;
pub mod gearbox_inertia;
pub mod gearbox_loss;
pub mod oil_pump;
pub mod residual;
