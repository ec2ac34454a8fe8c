"""The reproduction of the paper's model figures and Table 3 (``rodnlp reproduce``)."""
