//! Module paths (`fnet.trunk.layer1.0.conv1.weight`) as burn's visitors and mappers walk a
//! network: struct fields and list indices, without enum variant names (which norm or which
//! converter a layer is does not belong in its name).

/// The path so far; feed it `enter_module` / `exit_module`.
#[derive(Clone, Debug, Default)]
pub struct PathStack(Vec<String>);

impl PathStack {
    pub fn enter(&mut self, name: &str, container: &str) {
        if !container.starts_with("Enum:") {
            self.0.push(name.to_string());
        }
    }

    pub fn exit(&mut self, container: &str) {
        if !container.starts_with("Enum:") {
            self.0.pop();
        }
    }

    pub fn path(&self) -> String {
        self.0.join(".")
    }
}
