"""Detections -> plans (``foonkit build``): ``build`` (one recording or many, the domain of
each), ``naive`` (the paper's method), ``viterbi`` (the grammar-constrained decoder, its
parameters in ``params``; ``DecodeParams.robust()`` for weak recognizers), ``evidence``,
``priors`` and ``durations`` (the decoder's optional priors), ``assemble`` (instance tracking
and plan assembly). Import what you use from its modules."""
