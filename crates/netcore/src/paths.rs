//! Module paths (`fnet.trunk.layer1.0.conv1.weight`) as burn's visitors and mappers walk a
//! network: struct fields and list indices, without enum variant names (which norm or which
//! converter a layer is does not belong in its name).

/// The path so far; feed it `enter_module` / `exit_module`.
#[derive(Clone, Debug, Default)]
pub struct PathStack(Vec<String>);

impl PathStack {
    /// From `enter_module`: pushes `name`, unless `container` is an enum (`Enum:…`).
    pub fn enter(&mut self, name: &str, container: &str) {
        if !container.starts_with("Enum:") {
            self.0.push(name.to_string());
        }
    }

    /// From `exit_module`: pops what the matching [`PathStack::enter`] pushed.
    pub fn exit(&mut self, container: &str) {
        if !container.starts_with("Enum:") {
            self.0.pop();
        }
    }

    /// The names so far joined with dots (`fnet.trunk.conv1`); empty at the top.
    pub fn path(&self) -> String {
        self.0.join(".")
    }
}
