//! Checks that `abm::random::PyRandom` reproduces CPython's `random` module (MODEL.md §7).
//!
//! Expected values come from `/usr/bin/python3` itself, run by this test: for seeds 30 and 7, one
//! continuous stream after `random.seed(seed)` gives 1000 × `getrandbits(32)`, 1000 ×
//! `randint(1, 5)`, 100 rounds of `choice` over lists of length 1..=8, and `shuffle` of
//! `list(range(10197))` (the size of the 100 × 100 lattice without corners). The test fails (it
//! does not skip) when python3 is missing.

use abm_fenicsx::abm::PyRandom;
use std::process::Command;

const SCRIPT: &str = r#"
import json, random, sys
seed = int(sys.argv[1])
random.seed(seed)
bits = [random.getrandbits(32) for _ in range(1000)]
ints = [random.randint(1, 5) for _ in range(1000)]
choices = []
for _ in range(100):
    for m in range(1, 9):
        choices.append(random.choice(list(range(m))))
x = list(range(10197))
random.shuffle(x)
tail = random.getrandbits(32)
print(json.dumps({"bits": bits, "ints": ints, "choices": choices, "shuffle": x, "tail": tail}))
"#;

fn python(seed: u64) -> serde_json::Value {
    let out = Command::new("/usr/bin/python3")
        .arg("-c")
        .arg(SCRIPT)
        .arg(seed.to_string())
        .output()
        .expect("running /usr/bin/python3 (required by this test)");
    assert!(
        out.status.success(),
        "python3 failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("python3 printed JSON")
}

fn as_u64s(v: &serde_json::Value) -> Vec<u64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_u64().expect("integer"))
        .collect()
}

fn check(seed: u64) {
    let want = python(seed);
    let mut r = PyRandom::new(seed);
    let bits: Vec<u64> = (0..1000).map(|_| u64::from(r.getrandbits(32))).collect();
    assert_eq!(bits, as_u64s(&want["bits"]), "getrandbits(32), seed {seed}");
    let ints: Vec<u64> = (0..1000).map(|_| r.randint(1, 5) as u64).collect();
    assert_eq!(ints, as_u64s(&want["ints"]), "randint(1, 5), seed {seed}");
    let mut choices = Vec::new();
    for _ in 0..100 {
        for m in 1..=8u64 {
            let list: Vec<u64> = (0..m).collect();
            choices.push(*r.choice(&list).expect("non-empty"));
        }
    }
    assert_eq!(choices, as_u64s(&want["choices"]), "choice, seed {seed}");
    let mut x: Vec<u64> = (0..10197).collect();
    r.shuffle(&mut x);
    assert_eq!(
        x,
        as_u64s(&want["shuffle"]),
        "shuffle of 10197, seed {seed}"
    );
    assert_eq!(
        u64::from(r.getrandbits(32)),
        want["tail"].as_u64().unwrap(),
        "stream after shuffle"
    );
}

#[test]
fn seed_30_matches_cpython() {
    check(30);
}

#[test]
fn seed_7_matches_cpython() {
    check(7);
}

#[test]
fn rand_core_rng_is_the_raw_stream() {
    use rand_core::Rng;
    let mut a = PyRandom::new(30);
    let mut b = PyRandom::new(30);
    for _ in 0..10 {
        assert_eq!(a.next_u32(), b.getrandbits(32));
    }
}
