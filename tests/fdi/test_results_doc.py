"""docs/results.md: refreshing the envelope section alone writes what a whole regeneration
writes (session 11 found one blank line between them)."""

from acsflow import results_doc


def test_refresh_envelope_equals_whole_generation(tmp_path, monkeypatch):
    first = [results_doc.ENVELOPE_MARKERS[0], "## envelope", "", "table A",
             results_doc.ENVELOPE_MARKERS[1], ""]
    second = first[:3] + ["table B"] + first[4:]
    before, notes = ["# Results", "", "campaign text", ""], ["## Where and why\n", "notes\n"]

    def whole(section):  # results_doc.main's join
        return "\n".join(before + section + ["".join(notes)]).rstrip() + "\n"

    path = tmp_path / "results.md"
    path.write_text(whole(first))
    monkeypatch.setattr(results_doc, "envelope_section", lambda: second)
    results_doc.refresh_envelope(str(path))
    assert path.read_text() == whole(second)
    results_doc.refresh_envelope(str(path))  # idempotent
    assert path.read_text() == whole(second)
