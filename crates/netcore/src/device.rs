//! Choosing the burn device by name: `cpu` (burn-flex, the default), `ndarray`, `wgpu`, `cuda`
//! (the last three only in builds with the matching feature), for inference and training alike.

use burn::prelude::*;

/// The device named `name` cannot be used, for `reason` (not built in, unknown, a bad index).
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
#[error("device {name:?} is not available: {reason}")]
pub struct DeviceError {
    /// The name as given.
    pub name: String,
    /// Why it cannot be used.
    pub reason: String,
}

fn unavailable(name: &str, reason: impl Into<String>) -> DeviceError {
    DeviceError {
        name: name.to_string(),
        reason: reason.into(),
    }
}

/// The device names this build knows.
pub fn known() -> Vec<&'static str> {
    let mut v = vec!["cpu"];
    if cfg!(feature = "ndarray") {
        v.push("ndarray");
    }
    if cfg!(feature = "wgpu") {
        v.push("wgpu");
    }
    if cfg!(feature = "cuda") {
        v.push("cuda");
    }
    v
}

/// The device called `name`, optionally with an index: `wgpu:1` (the second discrete GPU;
/// plain `wgpu` is wgpu's default adapter), `cuda:1`. The CPU backends have one device.
pub fn device(name: &str) -> Result<Device, DeviceError> {
    if let Some((base, index)) = name.split_once(':') {
        let index: usize = index
            .parse()
            .map_err(|_| unavailable(name, "the index after ':' must be a number"))?;
        return indexed(name, base, index);
    }
    let missing = |feature: &str| {
        unavailable(
            name,
            format!(
                "this fogbench was built without the `{feature}` feature (cargo build --release --features {feature})"
            ),
        )
    };
    match name {
        "cpu" | "flex" => Ok(Device::flex()),
        "ndarray" => {
            #[cfg(feature = "ndarray")]
            {
                #[allow(deprecated)]
                return Ok(Device::ndarray());
            }
            #[allow(unreachable_code)]
            Err(missing("ndarray"))
        }
        "wgpu" => {
            #[cfg(feature = "wgpu")]
            {
                return Ok(Device::wgpu(burn::tensor::DeviceKind::DefaultDevice));
            }
            #[allow(unreachable_code)]
            Err(missing("wgpu"))
        }
        "cuda" => {
            #[cfg(feature = "cuda")]
            {
                return Ok(Device::cuda(0));
            }
            #[allow(unreachable_code)]
            Err(missing("cuda"))
        }
        other => Err(unavailable(
            other,
            format!("unknown device (known: {})", known().join(", ")),
        )),
    }
}

fn indexed(name: &str, base: &str, index: usize) -> Result<Device, DeviceError> {
    let _ = index;
    match base {
        "cpu" | "flex" | "ndarray" if index == 0 => device(base),
        "cpu" | "flex" | "ndarray" => Err(unavailable(
            name,
            "the CPU backends have one device, index 0 (repeat `cpu` to split a batch on it)",
        )),
        "wgpu" => {
            #[cfg(feature = "wgpu")]
            {
                return Ok(Device::wgpu(burn::tensor::DeviceKind::DiscreteGpu(index)));
            }
            #[allow(unreachable_code)]
            device("wgpu")
        }
        "cuda" => {
            #[cfg(feature = "cuda")]
            {
                return Ok(Device::cuda(index));
            }
            #[allow(unreachable_code)]
            device("cuda")
        }
        _ => device(base),
    }
}
