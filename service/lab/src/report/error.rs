//! The error every plotting function of [`crate::report`] returns.

/// Why a figure could not be produced.
///
/// Input is checked before anything is drawn, so [`PlotError::EmptyData`]
/// and [`PlotError::BadArgument`] never leave a file behind; a
/// [`PlotError::Drawing`] failure may leave a partial or no PNG.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlotError {
    /// The plotting backend failed: drawing, text layout or writing the
    /// PNG (e.g. the directory does not exist). Holds the backend's message.
    #[error("drawing failed: {0}")]
    Drawing(String),
    /// The embedded font could not be parsed or registered.
    #[error("the embedded font could not be registered")]
    Font,
    /// There is nothing to plot; the message names what is empty (the list
    /// of groups, one group, the time axis, ...).
    #[error("nothing to plot: {0}")]
    EmptyData(String),
    /// An argument cannot be plotted: lengths that differ, a non-finite
    /// value, an interval with its ends swapped, a non-positive value on a
    /// logarithmic axis. The message names the argument.
    #[error("bad argument: {0}")]
    BadArgument(String),
}

/// Maps a backend error to [`PlotError::Drawing`], keeping its message.
pub(crate) fn drawing<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError::Drawing(e.to_string())
}
