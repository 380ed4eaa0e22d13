"""The application layer: the ``smolu`` command line (:mod:`.cli`), study files (:mod:`.study`), results
folders (:mod:`.results`), figures (:mod:`.plots`) and progress bars (:mod:`.progress`)."""
