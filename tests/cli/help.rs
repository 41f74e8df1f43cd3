//! Each subcommand's help opens with its own description, the one the
//! top-level help lists for it (and not the doc comment of an argument
//! struct, which clap applies once a deferred subcommand is built).

use super::common::drumval;

#[test]
fn each_subcommand_help_opens_with_its_listed_description() {
    let (code, top, _) = drumval(&["--help"]);
    assert_eq!(code, 0);
    // Command lines start with two spaces; the lines of a wrapped
    // description with more.
    let mut listed: Vec<(String, String)> = Vec::new();
    for l in top
        .lines()
        .skip_while(|l| *l != "Commands:")
        .skip(1)
        .take_while(|l| l.starts_with("  "))
    {
        match (l.starts_with("   "), listed.last_mut()) {
            (true, Some((_, about))) => *about = format!("{about} {}", l.trim()),
            _ => {
                let (name, about) = l.trim().split_once(' ').unwrap_or((l.trim(), ""));
                listed.push((name.to_string(), about.trim().to_string()));
            }
        }
    }
    listed.retain(|(name, _)| name != "help");
    assert_eq!(listed.len(), 11, "{top}");
    for (name, about) in &listed {
        let (code, help, err) = drumval(&[name, "--help"]);
        assert_eq!(code, 0, "{name}: {err}");
        // The description runs to the first blank line, wrapped alike.
        let opening: Vec<&str> = help.lines().take_while(|l| !l.is_empty()).collect();
        assert_eq!(&opening.join(" "), about, "{name} --help");
    }
    let simulate = listed.iter().find(|(n, _)| n == "simulate").unwrap();
    assert_eq!(
        simulate.1,
        "Simulate a run of the 3-DOF model from rest and write the trajectory"
    );
}
