//! Plain-text helpers shared by the writers of generated files: line wrapping (C comments,
//! RON headers) and, in [`number`], the one number formatter. A leaf: nothing here imports
//! from the rest of the crate, so every layer may use it.

pub(crate) mod number;

/// The words of `text` in lines of at most `width` characters (a longer word gets a line of
/// its own); no lines for text without words.
pub(crate) fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines = Vec::new();
    let mut line = String::new();
    for word in text.split_whitespace() {
        if !line.is_empty() && line.chars().count() + 1 + word.chars().count() > width {
            lines.push(std::mem::take(&mut line));
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(word);
    }
    if !line.is_empty() {
        lines.push(line);
    }
    lines
}
