//! A command's failure: the message `main` prints after `error: ` and the exit code.

/// A failure with its exit code.
pub struct Failure {
    pub code: u8,
    pub message: String,
}

impl Failure {
    /// Bad input or usage (exit 2).
    pub fn input(message: impl Into<String>) -> Failure {
        Failure {
            code: 2,
            message: message.into(),
        }
    }
    /// The render or its output failed (exit 1).
    pub fn render(message: impl Into<String>) -> Failure {
        Failure {
            code: 1,
            message: message.into(),
        }
    }
}

impl From<illum_scene::SceneError> for Failure {
    fn from(e: illum_scene::SceneError) -> Failure {
        Failure::input(e.to_string())
    }
}
