//! `file:` URIs and local paths, in one place: the FMU side decodes `fmuResourceLocation`, the
//! master encodes it and decodes SSP `source` attributes.
//!
//! Forms accepted (RFC 8089 and what importers pass in practice), percent-decoded as UTF-8:
//! * `file:///p`, `file:/p`, `file://localhost/p`: the local path `/p`;
//! * on Windows also `file:///C:/p`, `file:/C:/p`, `file://localhost/C:/p` and the non-standard
//!   `file://C:/p` (drive letters), and UNC `file://server/share/p` -> `//server/share/p`;
//! * a plain path (not a URI), as some importers pass one.
//!
//! The Windows rules are applied when the code runs on Windows; [`path_text`] takes the choice as
//! an argument, so both rule sets are tested on any host.

use std::path::{Path, PathBuf};

/// The local path a `file:` URI (or plain path) names, by the rules of the host.
pub fn path_from_file_uri(uri: &str) -> Result<PathBuf, String> {
    path_text(uri, cfg!(windows)).map(PathBuf::from)
}

/// The path text of `uri` by the Windows rules (`windows = true`) or the POSIX rules.
pub fn path_text(uri: &str, windows: bool) -> Result<String, String> {
    let raw = if let Some(rest) = uri.strip_prefix("file://") {
        // An authority follows: empty or localhost is this machine.
        let (host, path) = match rest.find('/') {
            Some(i) => (&rest[..i], &rest[i..]),
            None => (rest, ""),
        };
        if host.is_empty() || host.eq_ignore_ascii_case("localhost") {
            path.to_string()
        } else if windows && is_drive(host) {
            // file://C:/p: a drive written where the host belongs (seen in the wild).
            format!("/{host}{path}")
        } else if windows {
            // UNC: \\server\share\p, written with forward slashes.
            format!("//{host}{path}")
        } else {
            return Err(format!(
                "URI {uri:?} names the host {host:?}: only local files are supported"
            ));
        }
    } else if let Some(rest) = uri.strip_prefix("file:") {
        rest.to_string()
    } else if uri.contains("://") {
        return Err(format!("URI {uri:?} is not a file: URI"));
    } else {
        return Ok(uri.to_string());
    };
    let decoded = percent_encoding::percent_decode_str(&raw)
        .decode_utf8()
        .map_err(|_| format!("URI {uri:?} does not decode to UTF-8"))?
        .into_owned();
    // /C:/p -> C:/p on Windows (the leading slash belongs to the URI's path, not to the drive).
    // and C|/p (the old RFC 1738 spelling) -> C:/p.
    if windows && decoded.len() >= 3 && decoded.starts_with('/') && is_drive(&decoded[1..3]) {
        return Ok(format!("{}:{}", &decoded[1..2], &decoded[3..]));
    }
    Ok(decoded)
}

/// A relative URI reference (an SSP `source="sub/a%20b.fmu"`) percent-decoded as UTF-8.
pub fn decode_reference(reference: &str) -> Result<String, String> {
    percent_encoding::percent_decode_str(reference)
        .decode_utf8()
        .map(|s| s.into_owned())
        .map_err(|_| format!("URI reference {reference:?} does not decode to UTF-8"))
}

fn is_drive(s: &str) -> bool {
    let b = s.as_bytes();
    b.len() == 2 && b[0].is_ascii_alphabetic() && (b[1] == b':' || b[1] == b'|')
}

/// The `file:` URI of a folder (with the trailing slash FMI 2.0 shows for resources), absolute,
/// percent-encoding what RFC 3986 does not allow in a path; Windows paths become
/// `file:///C:/...` and `file://server/share/...`.
pub fn folder_uri(path: &Path) -> String {
    let abs = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    folder_uri_text(&abs.to_string_lossy(), cfg!(windows))
}

/// [`folder_uri`] on path text, by the Windows (`\` separators, drives, UNC) or POSIX rules.
pub fn folder_uri_text(path: &str, windows: bool) -> String {
    let path = if windows {
        path.replace('\\', "/")
    } else {
        path.to_string()
    };
    let mut uri = String::from("file://");
    if windows && path.len() >= 2 && is_drive(&path[..2]) {
        uri.push('/');
    } else if windows && path.starts_with("//") {
        // UNC: the server becomes the URI's host.
        uri.push_str(&encode(&path[2..]));
        if !uri.ends_with('/') {
            uri.push('/');
        }
        return uri;
    }
    uri.push_str(&encode(&path));
    if !uri.ends_with('/') {
        uri.push('/');
    }
    uri
}

fn encode(path: &str) -> String {
    let mut out = String::with_capacity(path.len());
    for b in path.bytes() {
        match b {
            b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'-' | b'.' | b'_' | b'~' | b'/' | b':' => {
                out.push(b as char)
            }
            _ => out.push_str(&format!("%{b:02X}")),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn posix_forms_decode_to_the_same_folder() {
        for uri in [
            "file:///tmp/my%20fmu/resources",
            "file:/tmp/my%20fmu/resources",
            "file://localhost/tmp/my%20fmu/resources",
            "file://LOCALHOST/tmp/my%20fmu/resources",
            "/tmp/my fmu/resources",
        ] {
            assert_eq!(
                path_text(uri, false).unwrap(),
                "/tmp/my fmu/resources",
                "{uri}"
            );
        }
        assert!(path_text("file://server/share/x", false)
            .unwrap_err()
            .contains("\"server\""));
        assert!(path_text("http://example.org/x", false)
            .unwrap_err()
            .contains("not a file: URI"));
        assert!(path_text("file:///bad%FF", false).is_err());
    }

    #[test]
    fn windows_drive_and_unc_forms() {
        for uri in [
            "file:///C:/Users/a%20b/res",
            "file:/C:/Users/a%20b/res",
            "file://localhost/C:/Users/a%20b/res",
            "file://C:/Users/a%20b/res",
            "file:///C|/Users/a%20b/res",
        ] {
            assert_eq!(path_text(uri, true).unwrap(), "C:/Users/a b/res", "{uri}");
        }
        assert_eq!(
            path_text("file://server/share/fmu/res", true).unwrap(),
            "//server/share/fmu/res"
        );
        // POSIX rules keep the slash: /C:/x is a valid (odd) POSIX path.
        assert_eq!(path_text("file:///C:/x", false).unwrap(), "/C:/x");
    }

    #[test]
    fn relative_references_are_decoded() {
        assert_eq!(decode_reference("a%20b%2Fc").unwrap(), "a b/c");
        assert_eq!(decode_reference("100%").unwrap(), "100%");
        assert!(decode_reference("x%FF").is_err());
    }

    #[test]
    fn folder_uris_round_trip() {
        assert_eq!(
            folder_uri_text("/tmp/a b/resources", false),
            "file:///tmp/a%20b/resources/"
        );
        assert_eq!(
            folder_uri_text("C:\\Temp\\a b\\resources", true),
            "file:///C:/Temp/a%20b/resources/"
        );
        assert_eq!(
            folder_uri_text("\\\\server\\share\\res", true),
            "file://server/share/res/"
        );
        for (path, windows) in [
            ("/tmp/x%y #1/r", false),
            ("C:/Temp/ü/r", true),
            ("//server/share/r", true),
        ] {
            let back = path_text(&folder_uri_text(path, windows), windows).unwrap();
            assert_eq!(back.trim_end_matches('/'), path, "{path}");
        }
    }
}
