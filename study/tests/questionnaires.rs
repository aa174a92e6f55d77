//! Questionnaire validation: what a web form may submit and what is refused.

use fencing_study::questionnaire::{AnswerValue, FormAnswers, QuestionnaireKind};

fn form(pairs: &[(&str, &[&str])]) -> FormAnswers {
    pairs
        .iter()
        .map(|(k, v)| ((*k).to_owned(), v.iter().map(|s| (*s).to_owned()).collect()))
        .collect()
}

fn full_tam() -> FormAnswers {
    form(&[
        ("tam.pu", &["4"]),
        ("tam.peou", &["3"]),
        ("tam.att", &["5"]),
        ("tam.itu", &["4"]),
        ("tam.penj", &["5"]),
        ("tam.de", &["4"]),
        ("tam.ie", &["2"]),
    ])
}

#[test]
fn tam_has_the_seven_items_of_table_4_2_on_a_5_point_scale() {
    let q = QuestionnaireKind::Tam.build("end", &[1, 2]);
    let ids: Vec<&str> = q.items.iter().map(|i| i.id.as_str()).collect();
    assert_eq!(
        ids,
        ["tam.pu", "tam.peou", "tam.att", "tam.itu", "tam.penj", "tam.de", "tam.ie"]
    );
    let v = q.validate(&full_tam()).unwrap();
    assert_eq!(v.answers[0], ("tam.pu".to_owned(), AnswerValue::Likert(4)));
    let rows = v.to_rows(&q);
    assert_eq!(rows.len(), 7);
    assert_eq!(rows[6].value_number, Some(2.0));
}

#[test]
fn a_six_on_a_five_point_item_is_refused_naming_item_and_value() {
    let q = QuestionnaireKind::Tam.build("end", &[1]);
    let mut f = full_tam();
    f.insert("tam.pu".into(), vec!["6".into()]);
    let e = q.validate(&f).unwrap_err();
    assert_eq!(e.0.len(), 1);
    assert_eq!(e.0[0].field, "tam.pu");
    assert_eq!(e.0[0].value.as_deref(), Some("6"));
    assert!(e.to_string().contains("5-point"), "{e}");
    for bad in ["0", "-1", "3.5", "four", "99999999999999999999"] {
        f.insert("tam.pu".into(), vec![bad.into()]);
        assert!(q.validate(&f).is_err(), "{bad}");
    }
}

#[test]
fn a_missing_required_item_is_refused_and_every_problem_listed() {
    let q = QuestionnaireKind::Tam.build("section-1", &[1]);
    let mut f = full_tam();
    f.remove("tam.ie");
    f.insert("tam.att".into(), vec!["".into()]);
    f.insert("tam.extra".into(), vec!["1".into()]);
    let e = q.validate(&f).unwrap_err();
    let fields: Vec<&str> = e.0.iter().map(|x| x.field.as_str()).collect();
    assert_eq!(fields, ["tam.extra", "tam.att", "tam.ie"], "{e}");
    assert!(e.0[2].reason.contains("required"));
}

#[test]
fn adjective_checklist_takes_one_or_more_and_others_needs_text() {
    let q = QuestionnaireKind::AdjectiveChecklist.build("section-1", &[1]);
    let v = q
        .validate(&form(&[
            ("adjectives", &["joyful", "exciting", "others"]),
            ("adjectives.other", &["sweaty"]),
        ]))
        .unwrap();
    // The questionnaire's order, not the submission's.
    assert_eq!(
        v.answers[0].1,
        AnswerValue::Checklist {
            selected: vec!["exciting".into(), "joyful".into(), "others".into()],
            other_text: Some("sweaty".into())
        }
    );
    let rows = v.to_rows(&q);
    assert_eq!(rows.len(), 11, "nine adjectives, others, others_text");
    assert!(rows
        .iter()
        .any(|r| r.item == "adjectives.boring" && r.value_number == Some(0.0)));
    assert!(rows
        .iter()
        .any(|r| r.item == "adjectives.others_text" && r.value_text == "sweaty"));

    assert!(q.validate(&form(&[])).is_err(), "none ticked");
    assert!(
        q.validate(&form(&[("adjectives", &["others"])])).is_err(),
        "others without text"
    );
    assert!(
        q.validate(&form(&[
            ("adjectives", &["joyful"]),
            ("adjectives.other", &["x"])
        ]))
        .is_err(),
        "text without others"
    );
    assert!(
        q.validate(&form(&[("adjectives", &["sleepy"])])).is_err(),
        "not on the list"
    );
    assert!(
        q.validate(&form(&[("adjectives", &["joyful", "joyful"])]))
            .is_err(),
        "twice"
    );
}

#[test]
fn pairwise_comparisons_cover_each_earlier_section() {
    assert!(QuestionnaireKind::PairwiseComparison
        .build("section-1", &[1])
        .is_empty());
    let q = QuestionnaireKind::PairwiseComparison.build("section-3", &[1, 2, 3]);
    assert_eq!(q.items.len(), 4);
    let mut f = FormAnswers::new();
    for i in &q.items {
        f.insert(i.id.clone(), vec!["more".into()]);
    }
    assert!(q.validate(&f).is_ok());
    f.insert(q.items[0].id.clone(), vec!["much more".into()]);
    assert!(q.validate(&f).is_err());
}

#[test]
fn short_questions_choose_a_section_or_equally() {
    let q = QuestionnaireKind::ShortQuestion4.build("end", &[1, 2]);
    assert!(q
        .validate(&form(&[
            ("sq4.choice", &["section-2"]),
            ("sq4.why", &["defensive"])
        ]))
        .is_ok());
    assert!(
        q.validate(&form(&[("sq4.choice", &["equally"])])).is_ok(),
        "why is optional"
    );
    assert!(q
        .validate(&form(&[("sq4.choice", &["section-3"])]))
        .is_err());
    assert!(q.validate(&form(&[("sq4.why", &["no choice"])])).is_err());
    let long = "x".repeat(5000);
    assert!(QuestionnaireKind::ShortQuestion1
        .build("end", &[1])
        .validate(&form(&[("sq1.change", &[long.as_str()])]))
        .is_err());
}

fn demographics_form(age: &str, hours: &str) -> FormAnswers {
    form(&[
        ("demo.age", &[age]),
        ("demo.sex", &["female"]),
        ("demo.exercise_hours", &[hours]),
        ("demo.exercise_forms", &["jogging", "others"]),
        ("demo.exercise_forms.other", &["climbing"]),
    ])
}

#[test]
fn demographics_store_numbers_as_numbers_and_the_forms_as_a_checklist() {
    let q = QuestionnaireKind::Demographics.build("start", &[]);
    assert_eq!(q.id, "start/demographics");
    assert_eq!(q.section_number(), None);
    let v = q.validate(&demographics_form(" 31 ", "2.5")).unwrap();
    assert_eq!(v.answers[0], ("demo.age".to_owned(), AnswerValue::Number(31.0)));
    assert_eq!(v.answers[2], ("demo.exercise_hours".to_owned(), AnswerValue::Number(2.5)));
    let rows = v.to_rows(&q);
    let row = |item: &str| rows.iter().find(|r| r.item == item).unwrap_or_else(|| panic!("{item}: {rows:?}"));
    assert_eq!((row("demo.age").value_text.as_str(), row("demo.age").value_number), ("31", Some(31.0)));
    assert_eq!(row("demo.sex").value_text, "female");
    assert_eq!(row("demo.exercise_forms.jogging").value_number, Some(1.0));
    assert_eq!(row("demo.exercise_forms.walking").value_number, Some(0.0));
    assert_eq!(row("demo.exercise_forms.others_text").value_text, "climbing");
    // The forms are optional (a person who does not exercise leaves them).
    let mut f = demographics_form("40", "0");
    f.remove("demo.exercise_forms");
    f.remove("demo.exercise_forms.other");
    assert!(q.validate(&f).is_ok());
}

#[test]
fn a_number_that_is_not_one_of_the_items_is_refused_naming_item_value_and_range() {
    let q = QuestionnaireKind::Demographics.build("start", &[]);
    for bad_age in ["17", "100", "28.5", "-1", "inf", "NaN", "-inf", "1e400", "thirty", "0x1C", "28,0"] {
        let e = q.validate(&demographics_form(bad_age, "3")).unwrap_err();
        assert_eq!(e.0.len(), 1, "{bad_age}: {e}");
        assert_eq!(e.0[0].field, "demo.age");
        assert_eq!(e.0[0].value.as_deref(), Some(bad_age));
        assert!(e.to_string().contains("years"), "{e}");
    }
    for bad_hours in ["3.25", "80.5", "-0.5", "nan"] {
        let e = q.validate(&demographics_form("30", bad_hours)).unwrap_err();
        assert_eq!(e.0[0].field, "demo.exercise_hours", "{bad_hours}: {e}");
    }
    // Decimal input of a whole number is the number; two values are refused.
    assert!(q.validate(&demographics_form("28.0", "3.50")).is_ok());
    let mut f = demographics_form("30", "3");
    f.insert("demo.age".into(), vec!["30".into(), "31".into()]);
    assert!(q.validate(&f).unwrap_err().to_string().contains("one number only"));
    f.remove("demo.age");
    assert!(q.validate(&f).unwrap_err().to_string().contains("required"));
}
