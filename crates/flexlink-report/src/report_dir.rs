//! Where a report is written and how: the output folder (whose files appear together or
//! not at all), the style its figures are drawn in, and the command line that made it,
//! which every page quotes so that it can be reproduced.

use flexlink::output::OutputDir;

use crate::plot::Style;

/// An output folder as the report writers see it; it reads as the [`OutputDir`] itself.
#[derive(Debug, Clone)]
pub struct ReportDir<'a> {
    dir: &'a OutputDir,
    style: Style,
    invocation: Option<String>,
}

impl<'a> ReportDir<'a> {
    /// `dir`, its figures in the screen style, no command line quoted.
    pub fn new(dir: &'a OutputDir) -> Self {
        ReportDir {
            dir,
            style: Style::Screen,
            invocation: None,
        }
    }

    /// Its figures drawn in `style`.
    pub fn styled(self, style: Style) -> Self {
        ReportDir { style, ..self }
    }

    /// Its pages quoting `command` as the way to reproduce them.
    pub fn made_by(self, command: impl Into<String>) -> Self {
        ReportDir {
            invocation: Some(command.into()),
            ..self
        }
    }

    /// The style of its figures.
    pub fn style(&self) -> Style {
        self.style
    }

    /// The command line its pages quote, if any.
    pub fn invocation(&self) -> Option<&str> {
        self.invocation.as_deref()
    }
}

impl std::ops::Deref for ReportDir<'_> {
    type Target = OutputDir;
    fn deref(&self) -> &OutputDir {
        self.dir
    }
}
