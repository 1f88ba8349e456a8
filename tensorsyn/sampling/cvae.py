"""A conditional VAE over one or more grasp parts (posture, position, rotation): one sampler stage.

It is the synergy cVAE (:class:`tensorsyn.synergy.CVAE`) generalised to several output parts: the
same MLPs, the same Gaussian posterior and KL term (:mod:`tensorsyn.synergy.nets`); only the
reconstruction terms differ, because a rotation is not Euclidean.

Euclidean parts (normalised posture, position in the unit sphere) are decoded as means and
trained on the squared error. The rotation part is a unit quaternion with one of two heads
(thesis Table 5.3): ``vmf`` decodes a mean direction and a concentration and is trained on the
antipodally symmetric von Mises-Fisher negative log-likelihood, then sampled exactly; ``nn`` decodes
a vector that is normalised, trained on 1 - (q . q_hat)^2 (also blind to the sign of q).
"""

from __future__ import annotations

from typing import Sequence

import torch
import torch.nn.functional as F
from torch import nn

from tensorsyn.sampling import vmf
from tensorsyn.synergy.nets import gaussian_posterior, kl_to_prior, mlp

ROTATION = "rotation"
HEADS = ("vmf", "nn")


class PartsCVAE(nn.Module):
    """cVAE: (parts, condition) -> z -> parts; ``parts`` maps names to widths, rotation is width 4."""

    def __init__(self, parts: dict[str, int], condition_dim: int, latent_dim: int, hidden: Sequence[int],
                 rotation_head: str = "vmf", kl_weight: float = 0.05, max_kappa: float = 1e4):
        super().__init__()
        if rotation_head not in HEADS:
            raise ValueError(f"rotation_head={rotation_head!r}: expected one of {HEADS}")
        self.parts, self.head, self.kl_weight, self.max_kappa = dict(parts), rotation_head, float(kl_weight), float(max_kappa)
        self.latent_dim = int(latent_dim)
        x_dim = sum(self.parts.values())
        out_dim = x_dim + (1 if ROTATION in self.parts and rotation_head == "vmf" else 0)
        self.encoder = mlp(x_dim + condition_dim, 2 * latent_dim, hidden)
        self.decoder = mlp(latent_dim + condition_dim, out_dim, list(hidden)[::-1])

    def _split(self, out: torch.Tensor) -> dict[str, torch.Tensor]:
        parts, start = {}, 0
        for name, width in self.parts.items():
            parts[name] = out[..., start:start + width]
            start += width
        if ROTATION in self.parts and self.head == "vmf":
            parts["kappa"] = 1.0 + F.softplus(out[..., start]).clamp(max=self.max_kappa)
        if ROTATION in parts:
            parts[ROTATION] = parts[ROTATION] / parts[ROTATION].norm(dim=-1, keepdim=True).clamp(min=1e-8)
        return parts

    def decode(self, z: torch.Tensor, c: torch.Tensor) -> dict[str, torch.Tensor]:
        return self._split(self.decoder(torch.cat([z, c], dim=-1)))

    def loss(self, x: dict[str, torch.Tensor], c: torch.Tensor) -> dict[str, torch.Tensor]:
        flat = torch.cat([x[n] for n in self.parts], dim=-1)
        loc, scale = gaussian_posterior(self.encoder(torch.cat([flat, c], dim=-1)))
        out = self.decode(loc + scale * torch.randn_like(loc), c)
        terms = {}
        recon = torch.zeros(())
        for name in self.parts:
            if name == ROTATION:
                if self.head == "vmf":
                    term = -vmf.log_prob(x[name], out[name], out["kappa"]).mean()
                else:
                    term = (1 - (x[name] * out[name]).sum(-1).pow(2)).mean()
            else:
                term = (out[name] - x[name]).pow(2).sum(-1).mean()
            terms[name] = term
            recon = recon + term
        kl = kl_to_prior(loc, scale)
        return {"loss": recon + self.kl_weight * kl, "kl": kl, **terms}

    @torch.no_grad()
    def sample(self, c: torch.Tensor, generator: torch.Generator | None = None) -> dict[str, torch.Tensor]:
        """One grasp part set per condition row: z from the prior, decoded; rotations drawn from the head."""
        z = torch.randn(c.shape[0], self.latent_dim, generator=generator, dtype=c.dtype)
        out = self.decode(z, c)
        if ROTATION in self.parts and self.head == "vmf":
            out[ROTATION] = vmf.sample(out[ROTATION], out["kappa"], generator)
        out.pop("kappa", None)
        return out
