"""MOG-Net: data collection, features, training and the learned scorer
(paper Sec. VI and VII-C). See docs/learning.md."""

from mogbench.learning.scorer import MogNetScorer, load_mognet

__all__ = ["MogNetScorer", "load_mognet"]
