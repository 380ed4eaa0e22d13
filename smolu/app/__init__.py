"""The application layer: the ``smolu`` command line (:mod:`.cli`), study files (:mod:`.study`, the common schema in
:mod:`.schema`), results folders and runs (:mod:`.results`), shared folder IO (:mod:`.storage`), figures
(:mod:`.plots`), progress bars (:mod:`.progress`) and one adapter per continuum model (:mod:`.adapters`: everything
model-specific; the other modules name no model)."""
