"""The one optimisation loop every iterative synergy model trains with.

Adam over shuffled minibatches, a tqdm bar, and each loss term logged once per epoch through an
optional torchrl ``Logger`` as ``<model name>/<term>``.
"""

from __future__ import annotations

from typing import Callable, Iterable

import torch
from tqdm.auto import tqdm

LossFn = Callable[[torch.Tensor], dict[str, torch.Tensor]]


def optimize(
    params: Iterable[torch.nn.Parameter],
    loss_fn: LossFn,
    n: int,
    *,
    epochs: int,
    batch_size: int | None,
    lr: float,
    name: str,
    logger=None,
    progress: bool = True,
) -> dict[str, float]:
    """Minimise ``loss_fn(rows)["loss"]``; ``rows`` index the ``n`` training rows (all if no batch size).

    Returns the last epoch's mean of every term ``loss_fn`` reports.
    """
    optimizer = torch.optim.Adam(list(params), lr=lr)
    batch_size = n if batch_size is None else min(int(batch_size), n)
    means: dict[str, float] = {}
    bar = tqdm(range(int(epochs)), desc=name, disable=not progress, leave=False)
    for epoch in bar:
        sums: dict[str, float] = {}
        batches = torch.randperm(n).split(batch_size)
        for rows in batches:
            terms = loss_fn(rows)
            optimizer.zero_grad(set_to_none=True)
            terms["loss"].backward()
            optimizer.step()
            for term, value in terms.items():
                sums[term] = sums.get(term, 0.0) + float(value.detach())
        means = {term: total / len(batches) for term, total in sums.items()}
        bar.set_postfix(loss=f"{means['loss']:.4g}", refresh=False)
        if logger is not None:
            for term, value in means.items():
                logger.log_scalar(f"{name}/{term}", value, step=epoch)
    return means
