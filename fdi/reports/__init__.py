"""What a study hands a reader: the thesis's tables from a sweep, the side-by-side with
the thesis, event times and Rerun recordings."""
