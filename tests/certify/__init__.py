"""Tests of certify/."""
