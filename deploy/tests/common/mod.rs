//! Helpers shared by the integration tests that drive `piper` servers.

use std::io::{BufRead, BufReader, Write};
use std::process::{Child, ChildStdout, Command, Stdio};

/// A line-oriented child process (`piper env` or `piper act`).
pub struct Server {
    child: Child,
    out: BufReader<ChildStdout>,
}

impl Server {
    /// Starts `piper ARGS` with piped stdin and stdout.
    pub fn start(args: &[&str]) -> Server {
        let mut child = Command::new(env!("CARGO_BIN_EXE_piper"))
            .args(args)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("start piper");
        let out = BufReader::new(child.stdout.take().expect("stdout"));
        Server { child, out }
    }

    /// Sends one request line and parses the reply line.
    pub fn ask(&mut self, request: &serde_json::Value) -> serde_json::Value {
        let stdin = self.child.stdin.as_mut().expect("stdin");
        writeln!(stdin, "{request}").expect("write a request");
        stdin.flush().expect("flush");
        let mut line = String::new();
        self.out.read_line(&mut line).expect("read a reply");
        serde_json::from_str(&line).unwrap_or_else(|e| panic!("{e}: {line}"))
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// The observation dict of a `piper env` reply, as `piper act` takes it.
pub fn obs_request(reply: &serde_json::Value) -> serde_json::Value {
    serde_json::json!({
        "observation": reply["observation"],
        "achieved_goal": reply["achieved_goal"],
        "desired_goal": reply["desired_goal"],
    })
}
