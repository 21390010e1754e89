//! Suggestions that help: a query word is corrected or
//! suggested only when it is plausibly a typo of a vocabulary word; an unknown
//! real word says that no motion is named with it and offers the vocabulary words
//! closest in meaning (built-in WordNet 3.0 motion synonyms), without replacing it.
//! The regression tests are named after the bug they guard against.

use buyofu::words::{
    ParsedQuery, Reason, Synonyms, Vocabulary, describe_unknown, parse_query, related_words,
};

fn parse(text: &str, vocab: &Vocabulary) -> ParsedQuery {
    parse_query(text, vocab, &Synonyms::default())
}

fn texts(q: &ParsedQuery) -> Vec<&str> {
    q.words.iter().map(|w| w.text.as_str()).collect()
}

fn strings(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

/// The words of the Bandai-Namco collection's names (motion contents and styles),
/// where `sit down` was asked "did you mean bow?".
fn bandai() -> Vocabulary {
    let contents = [
        "raise-up-left-hand",
        "raise-up-right-hand",
        "raise-up-both-hands",
        "run",
        "walk-turn-left",
        "walk-turn-right",
        "wave-left-hand",
        "wave-right-hand",
        "wave-both-hands",
        "walk",
        "walk-right",
        "walk-left",
        "walk-back",
        "guide",
        "dash",
        "byebye",
        "bye",
        "bow",
        "slash",
        "punch",
        "call",
        "respond",
        "kick",
        "dance-short",
        "dance-long",
    ];
    let styles = [
        "active",
        "angry",
        "childish",
        "chimpira",
        "elderly",
        "exhausted",
        "feminine",
        "giant",
        "happy",
        "masculine",
        "masculinity",
        "musical",
        "normal",
        "not-confident",
        "old",
        "proud",
        "sad",
        "tired",
        "youthful",
    ];
    let names: Vec<String> = contents
        .iter()
        .flat_map(|c| styles.iter().map(move |s| format!("{c} {s}")))
        .collect();
    Vocabulary::learn(names.iter().map(|s| s.as_str()))
}

/// The CMU mocap6 labels (JumpJack, Twist, ...): a collection without `walk`.
fn cmu() -> Vocabulary {
    Vocabulary::learn([
        "JumpJack",
        "Twist",
        "ArmCircle",
        "ToeTouchOneHand",
        "KneeRaise",
        "Squat",
    ])
}

#[test]
fn jump_is_not_a_typo_of_up() {
    let v = Vocabulary::learn(["up", "bow", "walk", "jack", "run", "hop"]);
    let q = parse("jump", &v);
    assert_eq!(texts(&q), ["jump"], "an unknown word stays as typed");
    assert!(q.corrections.is_empty(), "{:?}", q.corrections);
    assert!(q.suggestions.is_empty(), "{:?}", q.suggestions);
    assert_eq!(q.related.get("jump"), Some(&strings(&["hop"])));
    assert_eq!(
        describe_unknown("jump", &q.related["jump"], &[]),
        "no motion is named `jump`; closest in meaning: hop"
    );
}

#[test]
fn sit_down_is_not_a_typo_of_bow() {
    for v in [bandai(), Vocabulary::learn(["bow", "walk", "up", "run"])] {
        let q = parse("sit down", &v);
        assert_eq!(texts(&q), ["sit", "down"]);
        assert!(q.corrections.is_empty(), "{:?}", q.corrections);
        assert!(
            q.suggestions.values().flatten().all(|s| s != "bow"),
            "{:?}",
            q.suggestions
        );
        assert!(q.suggestions.is_empty(), "{:?}", q.suggestions);
    }
}

#[test]
fn walk_is_not_a_typo_of_jack() {
    for v in [Vocabulary::learn(["jack", "jump"]), cmu()] {
        let q = parse("walk", &v);
        assert_eq!(texts(&q), ["walk"]);
        assert!(q.corrections.is_empty(), "{:?}", q.corrections);
        assert!(q.suggestions.is_empty(), "{:?}", q.suggestions);
        assert!(q.related.is_empty(), "{:?}", q.related);
    }
}

#[test]
fn jog_offers_run_and_dash_in_group_order() {
    // Group order (run.v.01's own word, then its troponyms' words), not the
    // vocabulary's order or counts: `dash` is the more frequent word here.
    let v = Vocabulary::learn(["dash fast", "dash slow", "dash", "run"]);
    let q = parse("jog", &v);
    assert_eq!(texts(&q), ["jog"], "offered, not substituted");
    assert!(q.corrections.is_empty() && q.suggestions.is_empty());
    assert_eq!(q.related.get("jog"), Some(&strings(&["run", "dash"])));
    // Inflections of the unknown word find the same group.
    let q = parse("jogging", &v);
    assert_eq!(q.related.get("jogging"), Some(&strings(&["run", "dash"])));
}

#[test]
fn wlak_still_corrects_to_walk() {
    let v = Vocabulary::learn(["walk", "wave", "run", "raise right hand", "turn left"]);
    for (typed, meant) in [("wlak", "walk"), ("rihgt", "right"), ("rnu", "run")] {
        let q = parse(typed, &v);
        assert_eq!(texts(&q), [meant], "{typed}");
        assert_eq!(q.corrections.len(), 1, "{typed}");
        assert_eq!(q.corrections[0].reason, Reason::Typo);
        assert!(q.related.is_empty());
    }
}

#[test]
fn ambiguous_typo_is_suggested_not_corrected() {
    let v = Vocabulary::learn(["walk", "wave", "run"]);
    let q = parse("wale", &v);
    assert_eq!(texts(&q), ["wale"]);
    assert!(q.corrections.is_empty());
    assert_eq!(q.suggestions.get("wale"), Some(&strings(&["walk", "wave"])));
    assert!(q.related.is_empty(), "typos only get suggestions");
}

#[test]
fn user_synonym_overrides_builtin_group() {
    let v = Vocabulary::learn(["run", "dash", "walk"]);
    let s = Synonyms::from_toml("jog = \"walk\"").unwrap();
    let q = parse_query("jogging", &v, &s);
    assert_eq!(texts(&q), ["walk"], "the user's entry substitutes");
    assert_eq!(q.corrections[0].reason, Reason::Synonym);
    assert!(q.related.is_empty() && q.suggestions.is_empty());
    // Without the user's entry, the built-in group only offers.
    assert_eq!(parse("jog", &v).related["jog"], strings(&["run", "dash"]));
    // A user entry also adds words the built-in list lacks.
    let s = Synonyms::from_toml("moonwalk = \"walk back\"").unwrap();
    let v = Vocabulary::learn(["walk back", "run"]);
    assert!(related_words("moonwalk", &v).is_empty());
    assert_eq!(texts(&parse_query("moonwalk", &v, &s)), ["walk", "back"]);
}

#[test]
fn real_word_is_not_a_typo_of_a_neighbour() {
    // `wade` is one letter from `wave` but is a word of its own (a way of walking).
    let v = Vocabulary::learn(["wave", "walk"]);
    let q = parse("wade", &v);
    assert_eq!(texts(&q), ["wade"]);
    assert!(q.corrections.is_empty() && q.suggestions.is_empty());
    assert_eq!(q.related.get("wade"), Some(&strings(&["walk"])));
}

#[test]
fn unknown_words_on_the_real_collection_get_words_of_their_meaning() {
    let v = bandai();
    for (typed, want) in [
        ("sprint", vec!["run", "dash"]),
        ("strike", vec!["punch"]),
        ("goodbye", vec!["bye"]),
        ("curtsy", vec!["bow"]),
        ("beckon", vec!["wave"]),
        ("aged", vec!["old", "elderly"]),
        ("weary", vec!["tired", "exhausted"]),
    ] {
        let q = parse(typed, &v);
        assert_eq!(texts(&q), [typed]);
        assert!(q.corrections.is_empty(), "{typed}: {:?}", q.corrections);
        assert_eq!(q.related.get(typed), Some(&strings(&want)), "{typed}");
    }
    // Known words are untouched.
    let q = parse("kick happy", &v);
    assert_eq!(texts(&q), ["kick", "happy"]);
    assert!(q.related.is_empty() && q.corrections.is_empty());
}
